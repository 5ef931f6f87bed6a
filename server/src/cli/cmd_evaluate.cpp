// pss evaluate: scores the predictors on runs of any robot — a real robot's log imported by
// `pss import`, or the reference robot's runs — as DESIGN.md ("Real robot logs") fixes it.
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/evaluation_output.hpp"
#include "cli/world_options.hpp"
#include "pss/predictor/evaluation.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"

namespace pss::cli {

namespace {

namespace fs = std::filesystem;

// DIR/runs/0, DIR/runs/1, ... as long as they exist
std::vector<EvaluationRun> read_runs(const fs::path& dir) {
  std::vector<EvaluationRun> runs;
  for (int k = 0;; ++k) {
    const fs::path run = dir / "runs" / std::to_string(k);
    if (!fs::is_directory(run)) break;
    EvaluationRun r;
    r.truth = read_truth_log(run / "truth.jsonl");
    r.syncs = read_sync_log(run / "syncs.jsonl");
    runs.push_back(std::move(r));
  }
  if (runs.empty())
    throw Error((dir / "runs").string() + ": no runs (folders 0, 1, .. with truth.jsonl and " +
                "syncs.jsonl)");
  return runs;
}

}  // namespace

int run_evaluate(int argc, char** argv) {
  std::vector<OptionSpec> specs = {
      {"runs", "DIR", "a folder with runs/K/truth.jsonl and runs/K/syncs.jsonl (pss import)"},
      {"threads", "N", "runs in parallel (default: every core)"},
      {"no-plots", "", "skip the PNG plots"},
  };
  prepend_world_options(specs);
  append_evaluation_options(specs);
  const Args args(specs, argc, argv);
  if (args.help()) {
    std::cout << usage(
        "evaluate",
        "--world W --runs DIR [--predictors pss,extrapolation,pursuit] [--rate 10] [--spread]",
        "Predicts every DIR/runs/K at the rate from its packets (syncs.jsonl) and scores the\n"
        "predictions against its truth (truth.jsonl) by time since the last packet and by\n"
        "distance travelled since it, with 95% intervals over gaps. Writes DIR/runs/K/<predictor>\n"
        ".jsonl (lines of pss predict), DIR/results.json, DIR/results.md and the plots.",
        specs);
    return 0;
  }
  EvaluationParams params = evaluation_params(args);
  params.threads = static_cast<int>(args.integer_or("threads", 0, 0, 256));
  const fs::path dir = args.string("runs");
  const std::vector<EvaluationRun> runs = read_runs(dir);
  const auto world = load_world(args);
  const ValueIterationPlanner planner(*world);

  auto progress = [](int done, int total) {
    std::cerr << "\rpss evaluate: " << done << "/" << total << " runs"
              << (done == total ? "\n" : "") << std::flush;
  };
  const EvaluationResult result = evaluate_runs(*world, planner, runs, params, progress);

  // what the runs are: the import's record when there is one
  nlohmann::ordered_json header;
  header["runs"] = runs.size();
  header["rate"] = params.rate;
  std::ostringstream summary;
  summary << std::fixed << std::setprecision(2) << runs.size() << " runs in " << world->name();
  if (std::ifstream in(dir / "import.json"); in) {
    const auto imported = nlohmann::ordered_json::parse(in, nullptr, false);
    if (imported.is_object()) {
      header["import"] = imported;
      summary << ": " << imported.value("robot", "") << ", " << imported.value("duration_s", 0.0)
              << " s, " << imported.value("path_length_m", 0.0) << " m, a packet every "
              << imported.value("period", 0.0) << " s, " << imported.value("loss", 0.0) * 100.0
              << "% lost, goals the next stop or the path " << imported.value("ahead", 0.0)
              << " m on";
    }
  }
  summary << ".";
  std::cout << write_evaluation(dir, result, params.predictors, header, {},
                                "Predictors on " + dir.filename().string(), summary.str(),
                                !args.flag("no-plots"));
  return 0;
}

}  // namespace pss::cli
