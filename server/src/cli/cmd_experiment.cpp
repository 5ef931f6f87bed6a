// pss experiment: the paper's section 4 experiment, end to end (Figures 5, 6, 7, 9 and 10).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/reference_options.hpp"
#include "cli/world_options.hpp"
#include "pss/predictor/experiment.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"

#ifndef PSS_SAMPLES_DIR
#define PSS_SAMPLES_DIR "samples"
#endif

namespace pss::cli {

namespace {

namespace fs = std::filesystem;

nlohmann::ordered_json bins_json(const std::vector<Bin>& bins) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const auto& b : bins)
    out.push_back({{"from", b.from}, {"to", b.to}, {"mean", b.mean}, {"ci95", b.ci95}, {"n", b.n}});
  return out;
}

// the n-weighted mean of the bins from `from` on
double mean_from(const std::vector<Bin>& bins, double from) {
  double sum = 0.0;
  std::size_t n = 0;
  for (const auto& b : bins) {
    if (b.from + 1e-9 < from) continue;
    sum += b.mean * b.n;
    n += b.n;
  }
  return n > 0 ? sum / n : 0.0;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out.flush()) throw Error(path.string() + ": cannot write");
}

std::string results_markdown(const ExperimentResult& r, const ExperimentParams& p) {
  std::ostringstream md;
  md << std::fixed << std::setprecision(2);
  md << "# PSS versus extrapolation\n\n"
     << r.runs << " runs, a packet every " << p.period << " s, " << p.loss * 100.0
     << "% lost; mission " << r.length_m << " m in " << r.duration_s << " s ("
     << r.mean_speed * 100.0 << " cm/s on average).\n\n";
  const PredictorResult* pss = nullptr;
  const PredictorResult* ext = nullptr;
  for (const auto& pr : r.predictors) {
    if (pr.name == "pss") pss = &pr;
    if (pr.name == "extrapolation") ext = &pr;
  }
  auto table = [&](const char* title, const char* unit, auto member) {
    md << "## Mean displacement (m) by " << title << "\n\n| " << unit << " |";
    for (const auto& pr : r.predictors) md << " " << pr.name << " (± 95%) | n |";
    md << "\n|---|";
    for (std::size_t i = 0; i < r.predictors.size(); ++i) md << "---|---|";
    md << "\n";
    const auto& first = (r.predictors.front().*member);
    for (std::size_t k = 0; k < first.size(); ++k) {
      md << "| " << first[k].from << "–" << first[k].to << " |";
      for (const auto& pr : r.predictors) {
        const Bin& b = (pr.*member)[k];
        if (b.n == 0)
          md << " – | 0 |";
        else
          md << " " << b.mean << " ± " << b.ci95 << " | " << b.n << " |";
      }
      md << "\n";
    }
    md << "\n";
  };
  table("time since the last packet", "gap (s)", &PredictorResult::by_gap);
  table("distance travelled since the last packet", "distance (m)", &PredictorResult::by_distance);
  if (pss && ext) {
    const double a = mean_from(pss->by_gap, 6.0), b = mean_from(ext->by_gap, 6.0);
    md << "Gaps of 6 s and more: PSS " << a << " m, extrapolation " << b << " m (ratio "
       << (b > 0 ? a / b : 0.0) << ").\n";
  }
  if (!r.unreachable_goals.empty()) {
    md << "\nSkipped goals (unreachable in the model):";
    for (int g : r.unreachable_goals) md << " " << g + 1;
    md << "\n";
  }
  return md.str();
}

// the world's planning grid as a ROS map, for the plots' background
void write_map(const World& world, const fs::path& dir) {
  const OccupancyGrid& g = world.grid();
  std::ofstream pgm(dir / "map.pgm", std::ios::binary);
  pgm << "P5\n" << g.width() << " " << g.height() << "\n255\n";
  std::string row(g.width(), '\0');
  for (int y = g.height() - 1; y >= 0; --y) {
    for (int x = 0; x < g.width(); ++x) row[x] = g.occupied({x, y}) ? char(0) : char(254);
    pgm.write(row.data(), static_cast<std::streamsize>(row.size()));
  }
  std::ostringstream yaml;
  yaml << std::setprecision(17) << "image: map.pgm\nresolution: " << g.cell_size() << "\norigin: ["
       << g.origin().x() << ", " << g.origin().y()
       << ", 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  write_text(dir / "map.yaml", yaml.str());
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

int run_experiment(int argc, char** argv) {
  std::vector<OptionSpec> specs = {
      {"mission", "M", "mission file for the reference robot"},
      {"runs", "N",
       "runs, each with its own people, furniture, noise and packet phase (default 20)"},
      {"period", "S", "seconds between transmitted packets (default 6)"},
      {"loss", "P", "probability that a packet is lost (default 0.2)"},
      {"seed", "S", "seed of the whole experiment (default 1)"},
      {"threads", "N", "runs in parallel (default: every core)"},
      {"predictors", "LIST",
       "comma-separated predictors to score (default pss,extrapolation; also pursuit)"},
      {"no-plots", "", "skip the PNG plots"},
      {"out", "DIR", "output folder (created)"},
  };
  prepend_world_options(specs);
  append_reference_options(specs);
  const Args args(specs, argc, argv);
  if (args.help()) {
    std::cout << usage(
        "experiment",
        "--world W --mission M [--runs 20] [--period 6] [--loss 0.2] [--seed S] --out DIR",
        "Reproduces the paper's section 4: per run the reference robot drives the mission, its\n"
        "sync packets are sent every period with random loss, and PSS and extrapolation\n"
        "predict its position at 10 Hz. Writes DIR/results.json, DIR/results.md, the plots\n"
        "(DIR/*.png) and each run's files under DIR/runs/K/.",
        specs);
    return 0;
  }
  ExperimentParams params;
  params.reference = reference_params(args);
  params.runs = static_cast<int>(args.integer_or("runs", params.runs, 1, 1000));
  params.period = args.number_or("period", params.period);
  if (!(params.period >= 0.1 && params.period <= 120.0))
    throw Error("--period must lie in [0.1, 120] s");
  params.loss = args.number_or("loss", params.loss);
  if (!(params.loss >= 0.0 && params.loss < 1.0)) throw Error("--loss must lie in [0, 1)");
  params.seed =
      static_cast<std::uint64_t>(args.integer_or("seed", 1, 0, std::numeric_limits<long>::max()));
  params.threads = static_cast<int>(args.integer_or("threads", 0, 0, 256));
  if (args.has("predictors")) {
    params.predictors.clear();
    std::stringstream list(args.string("predictors"));
    for (std::string name; std::getline(list, name, ',');) {
      if (name != "pss" && name != "extrapolation" && name != "pursuit")
        throw Error("--predictors: unknown predictor '" + name + "' (pss, extrapolation, pursuit)");
      if (std::find(params.predictors.begin(), params.predictors.end(), name) !=
          params.predictors.end())
        throw Error("--predictors: '" + name + "' given twice");
      params.predictors.push_back(name);
    }
    if (params.predictors.empty()) throw Error("--predictors: the list is empty");
  }
  const fs::path out = args.string("out");
  const auto world = load_world(args);
  const Mission mission = load_mission(args.string("mission"), *world);
  const ValueIterationPlanner planner(*world);
  std::error_code ec;
  fs::create_directories(out / "runs", ec);
  if (ec) throw Error(out.string() + ": cannot create folder (" + ec.message() + ")");

  // the runs, with a progress bar
  auto progress = [](int done, int total) {
    constexpr int width = 30;
    const int filled = done * width / total;
    std::cerr << "\rpss experiment: [" << std::string(filled, '#')
              << std::string(width - filled, ' ') << "] " << done << "/" << total << " runs"
              << (done == total ? "\n" : "") << std::flush;
  };
  const ExperimentResult result = run_experiment(*world, planner, mission, params, progress);
  for (int g : result.unreachable_goals)
    std::cerr << "pss experiment: warning: goal " << g + 1
              << " is unreachable in the model; skipped\n";

  // per-run files, as pss predict reads and writes them
  for (int k = 0; k < result.runs; ++k) {
    const ExperimentRun& run = result.run_data[k];
    const fs::path dir = out / "runs" / std::to_string(k);
    fs::create_directories(dir, ec);
    if (ec) throw Error(dir.string() + ": cannot create folder (" + ec.message() + ")");
    ReferenceRun files = run.reference;
    files.syncs = run.arrived;
    write_run(files, dir);
    for (std::size_t p = 0; p < params.predictors.size(); ++p) {
      std::string text;
      for (const auto& s : run.predictions[p])
        text += prediction_line(s, params.predictors[p]) + "\n";
      write_text(dir / (params.predictors[p] + ".jsonl"), text);
    }
  }

  // results.json and results.md
  nlohmann::ordered_json j;
  j["runs"] = result.runs;
  j["mission"] = {{"length_m", result.length_m},
                  {"duration_s", result.duration_s},
                  {"mean_speed", result.mean_speed}};
  j["period"] = params.period;
  j["loss"] = params.loss;
  j["seed"] = params.seed;
  j["predictors"] = nlohmann::ordered_json::object();
  for (const auto& pr : result.predictors) {
    j["predictors"][pr.name] = {{"mean", pr.mean},
                                {"n", pr.n},
                                {"gap_6s_and_more", mean_from(pr.by_gap, 6.0)},
                                {"by_gap", bins_json(pr.by_gap)},
                                {"by_distance", bins_json(pr.by_distance)}};
  }
  j["skipped_goals"] = result.unreachable_goals;
  // each run's reference robot: what it did and how its world departed from the model
  j["run_summaries"] = nlohmann::ordered_json::array();
  for (const auto& run : result.run_data) {
    nlohmann::ordered_json summary = run_summary(run.reference);
    summary["packets_arrived"] = run.arrived.size();
    j["run_summaries"].push_back(std::move(summary));
  }
  write_text(out / "results.json", j.dump(2) + "\n");
  write_text(out / "results.md", results_markdown(result, params));
  write_map(*world, out);

  // the plots
  if (!args.flag("no-plots")) {
    const fs::path script = plot_script();
    // Debian's interpreter first: python3-matplotlib is installed for it
    const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    const std::string command = python + " '" + script.string() + "' '" + out.string() + "'";
    if (!fs::exists(script) || std::system(command.c_str()) != 0)
      std::cerr << "pss experiment: warning: no plots (needs python3 with matplotlib and "
                << script.string() << ")\n";
  }
  std::cout << results_markdown(result, params);
  return 0;
}

}  // namespace pss::cli
