// What `pss evaluate` and `pss experiment` write of an evaluation: each run's predictions
// (`runs/K/<predictor>.jsonl`, lines of `pss predict`), results.json, results.md and the plots.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "pss/predictor/evaluation.hpp"
#include "pss/predictor/log_import.hpp"

namespace pss::cli {

// --predictors LIST, --rate HZ, --spread: the options of the evaluation both commands take
void append_evaluation_options(std::vector<OptionSpec>& specs);
EvaluationParams evaluation_params(const Args& args);

// --runs, --period, --loss, --seed: how the packets of a robot reach a viewer, for
// `pss experiment` and `pss import`; each checked, the defaults kept where absent
struct PacketOptions {
  int runs = 6;
  double period = 6.0;
  double loss = 0.25;
  std::uint64_t seed = 1;
};
PacketOptions packet_options(const Args& args, PacketOptions defaults);

// --goals, --plan (and --ahead, the old form of --goals waypoint:M): what the robot's syncs tell
// of its intent, for `pss import` and `pss experiment`; --ahead together with --goals is a
// UsageError
void intent_options(const Args& args, GoalParams& goals);
// the --goals and --plan options (`fallback`: what the syncs tell without --goals)
void append_intent_options(std::vector<OptionSpec>& specs, const std::string& fallback);

// A truth log and a sync log (`pss predict`'s input); throw pss::Error when they cannot be
// written
void write_truth_log(const std::filesystem::path& file, const std::vector<TruthSample>& truth);
void write_sync_log(const std::filesystem::path& file, const std::vector<SyncMessage>& syncs);
// DIR/truth.jsonl and DIR/syncs.jsonl, DIR created
void write_truth_and_syncs(const std::filesystem::path& dir, const std::vector<TruthSample>& truth,
                           const std::vector<SyncMessage>& syncs);

// Writes the predictions of run K to DIR/runs/K/, DIR/results.json (`header`'s fields first,
// then the predictors, the comparisons and `trailer`'s fields) and DIR/results.md (`title` and
// `summary` above the tables), then the plots unless `plots` is false (a warning when they
// cannot be made). Returns the markdown.
std::string write_evaluation(const std::filesystem::path& dir, const EvaluationResult& result,
                             const std::vector<std::string>& predictors,
                             nlohmann::ordered_json header, const nlohmann::ordered_json& trailer,
                             const std::string& title, const std::string& summary, bool plots);

}  // namespace pss::cli
