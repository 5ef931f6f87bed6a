// pss import carmen: a real robot's SLAM-corrected CARMEN log becomes what PSS is evaluated on
// (DESIGN.md, "Real robot logs"): a ROS map from its scans, a dense 10 Hz truth and sync streams
// with loss, one folder per run, that `pss evaluate` scores.
#include <cctype>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/evaluation_output.hpp"
#include "pss/predictor/carmen_log.hpp"
#include "pss/predictor/log_import.hpp"
#include "pss/predictor/ros_map.hpp"

namespace pss::cli {

namespace {

namespace fs = std::filesystem;

constexpr double kTruthRate = 10.0;  // Hz

// a robot id from the log's file name: what precedes the first dot, [A-Za-z0-9_-] only
std::string robot_id(const fs::path& log) {
  std::string id = log.filename().string();
  id = id.substr(0, id.find('.'));
  for (char& c : id)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') c = '_';
  if (id.size() > 64) id.resize(64);
  return id.empty() ? "robot" : id;
}

int import_carmen(int argc, char** argv) {
  std::vector<OptionSpec> specs = {
      {"out", "DIR", "output folder (created)"},
      {"runs", "N", "sync streams, each with its own packet phase and losses (default 6)"},
      {"period", "S", "seconds between packets sent (default 6)"},
      {"loss", "P", "probability that a packet is lost (default 0.25)"},
      {"seed", "S", "seed of the losses (default 1)"},
      {"ahead", "M", "a goal farther along the path than the next stop is this far on (default 8)"},
  };
  // the log is the one argument that is not an option
  if (argc >= 1 && std::string(argv[0]) != "--help" && std::string(argv[0]) != "-h" &&
      std::string(argv[0]).rfind("--", 0) == 0)
    throw Error("the log comes first: pss import carmen LOG[.gz] --out DIR (see --help)");
  const bool has_log = argc >= 1 && std::string(argv[0]).rfind("-", 0) != 0;
  const Args args(specs, has_log ? argc - 1 : argc, has_log ? argv + 1 : argv);
  if (args.help()) {
    std::cout << usage(
        "import carmen",
        "LOG[.gz] --out DIR [--runs 6] [--period 6] [--loss 0.25] [--seed 1] "
        "[--ahead 8]",
        "Reads a SLAM-corrected CARMEN log (FLASER/RLASER/ROBOTLASER1 poses are the truth, ODOM\n"
        "the odometry) and writes DIR/map.yaml + DIR/map.pgm (5 cm, from the corrected scans),\n"
        "DIR/truth.jsonl (10 Hz, through every corrected pose, shaped by the odometry with its\n"
        "drift removed), DIR/import.json and DIR/runs/K/{truth,syncs}.jsonl: packets every period\n"
        "(phase shifted per run), each lost with probability loss, whose goal is the next place\n"
        "the robot stops or its path `ahead` metres on. Then: pss evaluate --world DIR/map.yaml\n"
        "--runs DIR.",
        specs);
    return 0;
  }
  if (!has_log) throw Error("missing the log: pss import carmen LOG[.gz] --out DIR");
  const fs::path log_path = argv[0];
  SyncStreamParams params;
  const PacketOptions packets =
      packet_options(args, {params.runs, params.period, params.loss, params.seed});
  params.runs = packets.runs;
  params.period = packets.period;
  params.loss = packets.loss;
  params.seed = packets.seed;
  params.goals.ahead = args.number_or("ahead", params.goals.ahead);
  if (!(params.goals.ahead > 0.0 && params.goals.ahead <= 1000.0))
    throw Error("--ahead must lie in (0, 1000] m");
  params.robot = robot_id(log_path);
  const fs::path out = args.string("out");

  // the log: the corrected poses, the odometry and the scans
  CarmenLog log = read_carmen_log(log_path);
  const std::size_t restamped = spread_odometry_stamps(log);
  std::vector<TimedPose> corrected;
  std::vector<RangeScan> scans;
  for (const auto& s : log.scans) {
    corrected.push_back({s.t, s.pose});
    scans.push_back({s.laser, s.start_angle, s.angle_step, s.max_range, s.ranges});
  }
  std::vector<OdometryPose> odometry;
  std::size_t resets = 0;
  for (const auto& o : log.odometry) {
    odometry.push_back({o.t, o.pose, o.reset});
    resets += o.reset ? 1 : 0;
  }

  // the truth, the streams (which check the log is long enough), the map; what is wrong with
  // the log names it
  auto of_log = [&](auto&& make) {
    try {
      return make();
    } catch (const Error& e) {
      throw Error(log_path.string() + ": " + e.what());
    }
  };
  const DenseTrajectory trajectory =
      of_log([&] { return DenseTrajectory(std::move(corrected), std::move(odometry)); });
  const std::vector<TruthSample> truth = trajectory.sample(kTruthRate);
  const auto streams = of_log([&] { return make_sync_streams(trajectory, truth, params); });
  const ScanMap map = of_log([&] { return build_scan_map(scans, truth); });

  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw Error(out.string() + ": cannot create folder (" + ec.message() + ")");
  write_ros_map(out / "map.yaml", map.grid, &map.seen);
  for (int k = 0; k < params.runs; ++k)
    write_truth_and_syncs(out / "runs" / std::to_string(k), truth, streams[k]);
  write_truth_log(out / "truth.jsonl", truth);

  // import.json: what was read and derived
  const auto& st = trajectory.stats();
  const SpeedStats speed = speed_stats(truth);
  nlohmann::ordered_json j;
  j["log"] = log_path.string();
  j["format"] = "carmen";
  j["robot"] = params.robot;
  j["lines"] = log.lines;
  j["skipped_lines"] = log.skipped;
  j["scans"] = log.scans.size();
  j["odometry_lines"] = log.odometry.size();
  j["odometry_resets"] = resets;
  j["odometry_restamped"] = restamped;
  j["corrected_poses"] = {{"kept", st.corrected_kept},
                          {"dropped_out_of_order", st.corrected_dropped}};
  j["odometry"] = {{"kept", st.odometry_kept},
                   {"dropped_out_of_order", st.odometry_dropped},
                   {"intervals_without", st.intervals_without_odometry},
                   {"max_drift_removed_m", st.max_correction}};
  j["start"] = trajectory.begin();
  j["duration_s"] = trajectory.end() - trajectory.begin();
  j["path_length_m"] = speed.length;
  j["speed"] = {{"p50", speed.p50},
                {"p90", speed.p90},
                {"p99", speed.p99},
                {"max", speed.max},
                {"driving_fraction", speed.driving_fraction}};
  j["truth_samples"] = truth.size();
  j["truth_rate"] = kTruthRate;
  j["map"] = {{"width", map.grid.width()},
              {"height", map.grid.height()},
              {"resolution", map.grid.cell_size()},
              {"origin", {map.grid.origin().x(), map.grid.origin().y()}},
              {"occupied_cells", map.grid.occupied_count()}};
  j["runs"] = params.runs;
  j["period"] = params.period;
  j["loss"] = params.loss;
  j["seed"] = params.seed;
  j["ahead"] = params.goals.ahead;
  j["syncs_per_run"] = nlohmann::ordered_json::array();
  for (const auto& s : streams) j["syncs_per_run"].push_back(s.size());
  std::ofstream file(out / "import.json");
  file << j.dump(2) << "\n";
  if (!file.flush()) throw Error((out / "import.json").string() + ": cannot write");
  std::cout << j.dump() << "\n";
  return 0;
}

}  // namespace

int run_import(int argc, char** argv) {
  const std::string formats = "carmen";
  if (argc < 1 || std::string(argv[0]) == "--help" || std::string(argv[0]) == "-h") {
    std::cout << "usage: pss import FORMAT LOG --out DIR [options]   (FORMAT: " << formats
              << "; pss import FORMAT --help)\n\nTurns a real robot's log into a map, a dense "
                 "truth and sync streams for pss evaluate.\n";
    return argc < 1 ? 2 : 0;
  }
  const std::string format = argv[0];
  if (format == "carmen") return import_carmen(argc - 1, argv + 1);
  throw Error("unknown log format '" + format + "' (" + formats + ")");
}

}  // namespace pss::cli
