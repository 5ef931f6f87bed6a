#include "cli/evaluation_output.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>

#include "pss/predictor/experiment.hpp"

#ifndef PSS_SAMPLES_DIR
#define PSS_SAMPLES_DIR "samples"
#endif

namespace pss::cli {

namespace {

namespace fs = std::filesystem;

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out.flush()) throw Error(path.string() + ": cannot write");
}

nlohmann::ordered_json bins_json(const std::vector<Bin>& bins) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const auto& b : bins) {
    nlohmann::ordered_json j = {{"from", b.from}, {"to", b.to}, {"mean", b.mean},
                                {"ci95", b.ci95}, {"n", b.n},   {"samples", b.samples}};
    if (b.within_2_spread) {
      j["within_2_spread"] = *b.within_2_spread;
      j["within_2_spread_ci95"] = b.within_2_spread_ci95;
      j["within_2_spread_interval"] = {b.within_2_spread_low, b.within_2_spread_high};
    }
    out.push_back(std::move(j));
  }
  return out;
}

// "better", "worse" or "tie": the paired difference against zero, with its interval
const char* verdict(const Bin& diff) {
  if (diff.n < 2) return "n/a";
  if (diff.mean + diff.ci95 < 0.0) return "better";
  if (diff.mean - diff.ci95 > 0.0) return "worse";
  return "tie";
}

std::string markdown(const EvaluationResult& r, const std::string& title,
                     const std::string& summary) {
  std::ostringstream md;
  md << std::fixed << std::setprecision(3);
  md << "# " << title << "\n\n" << summary << "\n\n";
  md << "Means over the query samples; ± is the 95% half-width over gaps (1.96 cluster-robust "
        "standard errors, the samples of one gap being one cluster), n the gaps that contribute. "
        "\"PSS − X\" is the paired difference on the same samples (negative: PSS is closer to "
        "the truth): better / worse when its interval excludes 0, tie otherwise.\n\n";

  // by time since the last packet, with the paired comparisons
  md << "## Mean displacement (m) by time since the last packet\n\n| gap (s) |";
  for (const auto& p : r.predictors) md << " " << p.name << " | n |";
  for (const auto& c : r.comparisons) md << " PSS − " << c.other << " |";
  md << "\n|---|";
  for (std::size_t i = 0; i < r.predictors.size(); ++i) md << "---|---|";
  for (std::size_t i = 0; i < r.comparisons.size(); ++i) md << "---|";
  md << "\n";
  const std::size_t gaps = r.predictors.empty() ? 0 : r.predictors.front().by_gap.size();
  for (std::size_t k = 0; k < gaps; ++k) {
    const Bin& first = r.predictors.front().by_gap[k];
    md << "| " << std::setprecision(0) << first.from << "–" << first.to << std::setprecision(3)
       << " |";
    for (const auto& p : r.predictors) {
      const Bin& b = p.by_gap[k];
      if (b.samples == 0)
        md << " – | 0 |";
      else
        md << " " << b.mean << " ± " << b.ci95 << " | " << b.n << " |";
    }
    for (const auto& c : r.comparisons) {
      const Bin& d = c.by_gap[k];
      if (d.samples == 0)
        md << " – |";
      else
        md << " " << std::showpos << d.mean << std::noshowpos << " ± " << d.ci95 << " "
           << verdict(d) << " |";
    }
    md << "\n";
  }
  md << "\n";

  // pooled from 6 s
  for (const auto& c : r.comparisons) {
    const auto other = std::find_if(r.predictors.begin(), r.predictors.end(),
                                    [&](const PredictorResult& p) { return p.name == c.other; });
    const auto pss = std::find_if(r.predictors.begin(), r.predictors.end(),
                                  [](const PredictorResult& p) { return p.name == "pss"; });
    md << "From 6 s to 20 s after the packet: PSS " << pss->from_6s << " m, " << c.other << " "
       << other->from_6s << " m, ratio " << std::setprecision(2) << c.ratio_6s << " (95% "
       << c.ratio_6s_lo << "–" << c.ratio_6s_hi << " over gaps)." << std::setprecision(3) << "\n";
  }
  md << "\n";

  // by distance travelled
  md << "## Mean displacement (m) by distance travelled since the last packet\n\n| distance (m) |";
  for (const auto& p : r.predictors) md << " " << p.name << " | n |";
  md << "\n|---|";
  for (std::size_t i = 0; i < r.predictors.size(); ++i) md << "---|---|";
  md << "\n";
  const std::size_t distances = r.predictors.empty() ? 0 : r.predictors.front().by_distance.size();
  for (std::size_t k = 0; k < distances; ++k) {
    const Bin& first = r.predictors.front().by_distance[k];
    md << "| " << std::setprecision(1) << first.from << "–" << first.to << std::setprecision(3)
       << " |";
    for (const auto& p : r.predictors) {
      const Bin& b = p.by_distance[k];
      if (b.samples == 0)
        md << " – | 0 |";
      else
        md << " " << b.mean << " ± " << b.ci95 << " | " << b.n << " |";
    }
    md << "\n";
  }

  // calibration of the spread, where a predictor gave one
  for (const auto& p : r.predictors) {
    if (std::none_of(p.by_gap.begin(), p.by_gap.end(),
                     [](const Bin& b) { return b.within_2_spread.has_value(); }))
      continue;
    md << "\n## Calibration of " << p.name
       << "'s spread: share of samples within 2 spreads of the truth (its 95% interval over "
          "the bin's gaps)\n\n| gap (s) |";
    for (const auto& b : p.by_gap)
      md << " " << std::setprecision(0) << b.from << "–" << b.to << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < p.by_gap.size(); ++i) md << "---|";
    md << "\n| " << p.name << " |" << std::setprecision(2);
    for (const auto& b : p.by_gap) {
      if (b.within_2_spread)
        md << " " << *b.within_2_spread << " (" << b.within_2_spread_low << "–"
           << b.within_2_spread_high << ") |";
      else
        md << " – |";
    }
    md << "\n" << std::setprecision(3);
  }
  return md.str();
}

fs::path plot_script() {
  if (const char* env = std::getenv("PSS_SAMPLES_DIR"); env != nullptr && *env != '\0')
    return fs::path(env) / "experiment" / "plot_experiment.py";
  // an installed pss keeps the samples next to the models (PREFIX/share/pss)
  const fs::path installed = models_dir().parent_path() / "samples";
  if (fs::exists(installed / "experiment" / "plot_experiment.py"))
    return installed / "experiment" / "plot_experiment.py";
  return fs::path(PSS_SAMPLES_DIR) / "experiment" / "plot_experiment.py";
}

}  // namespace

void append_evaluation_options(std::vector<OptionSpec>& specs) {
  specs.push_back(
      {"predictors", "LIST",
       "comma-separated predictors to score (default pss,extrapolation; also pursuit, and oracle: "
       "the true route at the newest sync's speed, a reference only an evaluation has)"});
  specs.push_back({"rate", "HZ", "predictions per second of the truth (default 10)"});
  specs.push_back({"spread", "", "ask PSS for its uncertainty and score its calibration"});
}

EvaluationParams evaluation_params(const Args& args) {
  EvaluationParams p;
  if (args.has("predictors")) {
    p.predictors.clear();
    std::stringstream list(args.string("predictors"));
    for (std::string name; std::getline(list, name, ',');) {
      if (name != "pss" && name != "extrapolation" && name != "pursuit" && name != "oracle")
        throw Error("--predictors: unknown predictor '" + name +
                    "' (pss, extrapolation, pursuit, oracle)");
      if (std::find(p.predictors.begin(), p.predictors.end(), name) != p.predictors.end())
        throw Error("--predictors: '" + name + "' given twice");
      p.predictors.push_back(name);
    }
    if (p.predictors.empty()) throw Error("--predictors: the list is empty");
  }
  p.rate = args.number_or("rate", p.rate);
  if (!(p.rate > 0.0 && p.rate <= 100.0)) throw Error("--rate must lie in (0, 100] Hz");
  p.spread = args.flag("spread");
  return p;
}

void append_intent_options(std::vector<OptionSpec>& specs, const std::string& fallback) {
  specs.push_back(
      {"goals", "RULE",
       "the goal each sync tells: waypoint:M (the next stop, or the path's point M m on "
       "when that is nearer), stop (the next stop however far) or none (default " +
           fallback + ")"});
  specs.push_back({"plan", "M",
                   "each sync also carries the robot's route towards its next stop, at most M m, "
                   "a point every 0.5 m (default 0: none)"});
}

void intent_options(const Args& args, GoalParams& goals) {
  if (args.has("ahead") && args.has("goals"))
    throw UsageError("--ahead and --goals both say what goal the syncs carry: give one");
  if (args.has("goals")) {
    try {
      parse_goal_rule(args.string("goals"), goals);
    } catch (const Error& e) {
      throw Error(std::string("--goals: ") + e.what());
    }
  }
  if (args.has("ahead")) {
    goals.rule = GoalRule::waypoint;
    goals.ahead = args.number("ahead");
    if (!(goals.ahead > 0.0 && goals.ahead <= 1000.0))
      throw Error("--ahead must lie in (0, 1000] m");
  }
  goals.plan = args.number_or("plan", 0.0);
  if (!(goals.plan >= 0.0 && goals.plan <= 1000.0)) throw Error("--plan must lie in [0, 1000] m");
}

PacketOptions packet_options(const Args& args, PacketOptions p) {
  p.runs = static_cast<int>(args.integer_or("runs", p.runs, 1, 1000));
  p.period = args.number_or("period", p.period);
  if (!(p.period >= 0.1 && p.period <= 120.0)) throw Error("--period must lie in [0.1, 120] s");
  p.loss = args.number_or("loss", p.loss);
  if (!(p.loss >= 0.0 && p.loss < 1.0)) throw Error("--loss must lie in [0, 1)");
  p.seed = static_cast<std::uint64_t>(
      args.integer_or("seed", static_cast<long>(p.seed), 0, std::numeric_limits<long>::max()));
  return p;
}

void write_truth_log(const fs::path& file, const std::vector<TruthSample>& truth) {
  std::string text;
  for (const auto& s : truth) text += truth_line(s) + "\n";
  write_text(file, text);
}

void write_sync_log(const fs::path& file, const std::vector<SyncMessage>& syncs) {
  std::string text;
  for (const auto& m : syncs) text += to_json(m).dump() + "\n";
  write_text(file, text);
}

void write_truth_and_syncs(const fs::path& dir, const std::vector<TruthSample>& truth,
                           const std::vector<SyncMessage>& syncs) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create folder (" + ec.message() + ")");
  write_truth_log(dir / "truth.jsonl", truth);
  write_sync_log(dir / "syncs.jsonl", syncs);
}

std::string write_evaluation(const fs::path& dir, const EvaluationResult& result,
                             const std::vector<std::string>& predictors,
                             nlohmann::ordered_json header, const nlohmann::ordered_json& trailer,
                             const std::string& title, const std::string& summary, bool plots) {
  // each run's predictions, as pss predict prints them
  for (std::size_t k = 0; k < result.runs.size(); ++k) {
    const fs::path run = dir / "runs" / std::to_string(k);
    std::error_code ec;
    fs::create_directories(run, ec);
    if (ec) throw Error(run.string() + ": cannot create folder (" + ec.message() + ")");
    for (std::size_t p = 0; p < predictors.size(); ++p) {
      std::string text;
      for (const auto& s : result.runs[k].predictions[p])
        text += prediction_line(s, predictors[p]) + "\n";
      write_text(run / (predictors[p] + ".jsonl"), text);
    }
  }

  // results.json
  nlohmann::ordered_json& j = header;
  j["predictors"] = nlohmann::ordered_json::object();
  for (const auto& pr : result.predictors) {
    j["predictors"][pr.name] = {{"mean", pr.mean},
                                {"samples", pr.samples},
                                {"gaps", pr.gaps},
                                {"gap_6s_and_more", pr.from_6s},
                                {"by_gap", bins_json(pr.by_gap)},
                                {"by_distance", bins_json(pr.by_distance)}};
  }
  j["comparisons"] = nlohmann::ordered_json::object();
  for (const auto& c : result.comparisons) {
    nlohmann::ordered_json bins = bins_json(c.by_gap);
    for (std::size_t k = 0; k < bins.size(); ++k) bins[k]["verdict"] = verdict(c.by_gap[k]);
    j["comparisons"]["pss_vs_" + c.other] = {{"by_gap", std::move(bins)},
                                             {"ratio_6s", c.ratio_6s},
                                             {"ratio_6s_ci95", {c.ratio_6s_lo, c.ratio_6s_hi}}};
  }
  for (const auto& [key, value] : trailer.items()) j[key] = value;
  write_text(dir / "results.json", j.dump(2) + "\n");
  const std::string md = markdown(result, title, summary);
  write_text(dir / "results.md", md);

  // the plots
  if (plots) {
    const fs::path script = plot_script();
    // Debian's interpreter first: python3-matplotlib is installed for it
    const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    const std::string command = python + " '" + script.string() + "' '" + dir.string() + "'";
    if (!fs::exists(script) || std::system(command.c_str()) != 0)
      std::cerr << "pss: warning: no plots (needs python3 with matplotlib and " << script.string()
                << ")\n";
  }
  return md;
}

}  // namespace pss::cli
