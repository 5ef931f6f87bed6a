// pss import: a real robot's log becomes what PSS is evaluated on (DESIGN.md, "Real robot
// logs"): a ROS map from its scans (or the map given), a dense 10 Hz truth and sync streams with
// loss, one folder per run, that `pss evaluate` scores. `carmen` reads a SLAM-corrected CARMEN
// log, `rosbag` a ROS 1 bag's localisation, odometry, goal and laser topics; both then derive
// and write the same files here.
#include <cctype>
#include <fstream>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/evaluation_output.hpp"
#include "pss/bridge/rosbag_reader.hpp"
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

// the options every format takes: where to write and how the packets reach a viewer
std::vector<OptionSpec> import_specs() {
  std::vector<OptionSpec> specs = {
      {"out", "DIR", "output folder (created)"},
      {"runs", "N", "sync streams, each with its own packet phase and losses (default 6)"},
      {"period", "S", "seconds between packets sent (default 6)"},
      {"loss", "P", "probability that a packet is lost (default 0.25)"},
      {"seed", "S", "seed of the losses (default 1)"},
  };
  append_intent_options(specs, "waypoint:8");
  specs.push_back({"ahead", "M", "the same as --goals waypoint:M (not with --goals)"});
  return specs;
}

const char* const kImportSynopsis =
    "--out DIR [--runs 6] [--period 6] [--loss 0.25] [--seed 1] [--goals waypoint:8|stop|none] "
    "[--plan M]";

// The log (the one argument that is not an option) and the options after it; nullptr for the
// log when --help is all there is.
struct ImportArgs {
  const char* log = nullptr;
  Args args;
};
ImportArgs import_args(const std::string& format, const std::vector<OptionSpec>& specs, int argc,
                       char** argv) {
  const std::string first = argc >= 1 ? argv[0] : "";
  if (first != "--help" && first != "-h" && first.rfind("--", 0) == 0)
    throw Error("the log comes first: pss import " + format + " LOG --out DIR (see --help)");
  const bool has_log = argc >= 1 && first.rfind("-", 0) != 0;
  ImportArgs out{has_log ? argv[0] : nullptr,
                 Args(specs, has_log ? argc - 1 : argc, has_log ? argv + 1 : argv)};
  if (!out.args.help() && !has_log)
    throw Error("missing the log: pss import " + format + " LOG --out DIR");
  return out;
}

SyncStreamParams stream_params(const Args& args, const fs::path& log) {
  SyncStreamParams params;
  const PacketOptions packets =
      packet_options(args, {params.runs, params.period, params.loss, params.seed});
  params.runs = packets.runs;
  params.period = packets.period;
  params.loss = packets.loss;
  params.seed = packets.seed;
  intent_options(args, params.goals);
  params.robot = robot_id(log);
  return params;
}

// What a format reads of a log, for write_import.
struct ImportedLog {
  fs::path path;
  std::string format;
  std::vector<TimedPose> corrected;
  std::vector<OdometryPose> odometry;
  // the scans for the map, at their laser poses on the truth
  std::function<std::vector<RangeScan>(const DenseTrajectory&)> scans;
  fs::path map;                 // a map given instead (then `scans` is not asked)
  nlohmann::ordered_json read;  // what was read, first in import.json
};

// The truth, the streams and the map of a log, written to `out` with import.json; prints the
// summary. What is wrong with the log names it.
int write_import(ImportedLog log, SyncStreamParams params, const fs::path& out) {
  auto of_log = [&](auto&& make) {
    try {
      return make();
    } catch (const Error& e) {
      throw Error(log.path.string() + ": " + e.what());
    }
  };
  const DenseTrajectory trajectory =
      of_log([&] { return DenseTrajectory(std::move(log.corrected), std::move(log.odometry)); });
  const std::vector<TruthSample> truth = trajectory.sample(kTruthRate);
  const auto streams = of_log([&] { return make_sync_streams(trajectory, truth, params); });
  std::optional<ScanMap> built;
  std::optional<RosMap> given;
  if (log.map.empty())
    built = of_log([&] { return build_scan_map(log.scans(trajectory), truth); });
  else
    given = load_ros_map(log.map);
  const OccupancyGrid& grid = built ? built->grid : given->grid;

  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw Error(out.string() + ": cannot create folder (" + ec.message() + ")");
  write_ros_map(out / "map.yaml", grid, built ? &built->seen : nullptr);
  for (int k = 0; k < params.runs; ++k)
    write_truth_and_syncs(out / "runs" / std::to_string(k), truth, streams[k]);
  write_truth_log(out / "truth.jsonl", truth);

  // import.json: what was read and derived
  const auto& st = trajectory.stats();
  const SpeedStats speed = speed_stats(truth);
  nlohmann::ordered_json j;
  j["log"] = log.path.string();
  j["format"] = log.format;
  j["robot"] = params.robot;
  j.update(log.read);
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
  j["map"] = {{"source", built ? "scans" : log.map.string()},
              {"width", grid.width()},
              {"height", grid.height()},
              {"resolution", grid.cell_size()},
              {"origin", {grid.origin().x(), grid.origin().y()}},
              {"occupied_cells", grid.occupied_count()}};
  j["runs"] = params.runs;
  j["period"] = params.period;
  j["loss"] = params.loss;
  j["seed"] = params.seed;
  j["ahead"] = params.goals.ahead;
  j["goal_rule"] = goal_rule_name(params.goals);
  j["plan"] = params.goals.plan;
  j["syncs_per_run"] = nlohmann::ordered_json::array();
  for (const auto& s : streams) j["syncs_per_run"].push_back(s.size());
  std::ofstream file(out / "import.json");
  file << j.dump(2) << "\n";
  if (!file.flush()) throw Error((out / "import.json").string() + ": cannot write");
  std::cout << j.dump() << "\n";
  return 0;
}

int import_carmen(int argc, char** argv) {
  const std::vector<OptionSpec> specs = import_specs();
  const ImportArgs in = import_args("carmen", specs, argc, argv);
  if (in.args.help()) {
    std::cout << usage(
        "import carmen", std::string("LOG[.gz] ") + kImportSynopsis,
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
  ImportedLog log;
  log.path = in.log;
  log.format = "carmen";
  const SyncStreamParams params = stream_params(in.args, log.path);
  const fs::path out = in.args.string("out");

  // the log: the corrected poses, the odometry and the scans
  CarmenLog carmen = read_carmen_log(log.path);
  const std::size_t restamped = spread_odometry_stamps(carmen);
  auto scans = std::make_shared<std::vector<RangeScan>>();
  for (const auto& s : carmen.scans) {
    log.corrected.push_back({s.t, s.pose});
    scans->push_back({s.laser, s.start_angle, s.angle_step, s.max_range, s.ranges});
  }
  std::size_t resets = 0;
  for (const auto& o : carmen.odometry) {
    log.odometry.push_back({o.t, o.pose, o.reset});
    resets += o.reset ? 1 : 0;
  }
  log.scans = [scans](const DenseTrajectory&) { return std::move(*scans); };
  log.read = {{"lines", carmen.lines},        {"skipped_lines", carmen.skipped},
              {"scans", carmen.scans.size()}, {"odometry_lines", carmen.odometry.size()},
              {"odometry_resets", resets},    {"odometry_restamped", restamped}};
  return write_import(std::move(log), params, out);
}

int import_rosbag(int argc, char** argv) {
  std::vector<OptionSpec> specs = import_specs();
  const bridge::BagTopics defaults;
  specs.insert(specs.begin() + 1,
               {{"pose", "TOPIC", "localisation, the truth (default " + defaults.pose + ")"},
                {"odom", "TOPIC", "odometry, nav_msgs/Odometry (default " + defaults.odom + ")"},
                {"goal", "TOPIC",
                 "navigation goals, geometry_msgs/PoseStamped (default " + defaults.goal + ")"},
                {"scan", "TOPIC",
                 "laser, sensor_msgs/LaserScan, for the map (default " + defaults.scan + ")"},
                {"map", "MAP.yaml", "the robot's map (ROS map_server) instead of one from scans"}});
  const ImportArgs in = import_args("rosbag", specs, argc, argv);
  if (in.args.help()) {
    std::cout << usage(
        "import rosbag",
        std::string("BAG [--pose /amcl_pose] [--odom /odom] [--goal /move_base/current_goal] "
                    "[--scan /scan] [--map MAP.yaml] ") +
            kImportSynopsis,
        "Reads a ROS 1 bag and writes the files of pss import carmen: the truth through every\n"
        "localisation pose (geometry_msgs/PoseWithCovarianceStamped or PoseStamped, map frame),\n"
        "shaped between them by the odometry; each sync's goal the newest navigation goal given\n"
        "at or before its stamp (before the first, or without the topic: the next place the\n"
        "robot stops or its path `ahead` metres on); the map the one given (its unknown cells\n"
        "become free) or built from the laser scans, the laser taken at the robot's pose. Stamps\n"
        "are the messages' header times. Then: pss evaluate --world DIR/map.yaml --runs DIR.",
        specs);
    return 0;
  }
  bridge::BagTopics topics;
  topics.pose = in.args.string_or("pose", topics.pose);
  topics.odom = in.args.string_or("odom", topics.odom);
  topics.goal = in.args.string_or("goal", topics.goal);
  topics.scan = in.args.string_or("scan", topics.scan);
  ImportedLog log;
  log.path = in.log;
  log.format = "rosbag";
  log.map = in.args.string_or("map", "");
  SyncStreamParams params = stream_params(in.args, log.path);
  const fs::path out = in.args.string("out");

  // the bag's topics, as the carmen log's lines
  bridge::BagContents bag;
  try {
    bag = bridge::read_rosbag(log.path, topics);
  } catch (const bridge::BagError& e) {
    throw Error(e.what());
  }
  if (log.map.empty() && bag.scans.empty())
    throw Error(log.path.string() + ": no laser scans on " + topics.scan +
                " to build a map from; give the robot's map with --map MAP.yaml");
  for (const auto& p : bag.poses) log.corrected.push_back({p.t, {p.x, p.y, p.theta}});
  for (const auto& o : bag.odometry) log.odometry.push_back({o.t, {o.x, o.y, o.theta}, false});
  for (const auto& g : bag.goals) params.given_goals.push_back({g.t, {g.x, g.y}});
  std::stable_sort(params.given_goals.begin(), params.given_goals.end(),
                   [](const TimedGoal& a, const TimedGoal& b) { return a.t < b.t; });
  auto scans = std::make_shared<std::vector<bridge::BagScan>>(std::move(bag.scans));
  log.scans = [scans](const DenseTrajectory& truth) {
    std::vector<RangeScan> out;
    for (auto& s : *scans)
      if (s.t >= truth.begin() && s.t <= truth.end())
        out.push_back(
            {truth.at(s.t), s.angle_min, s.angle_increment, s.range_max, std::move(s.ranges)});
    return out;
  };
  nlohmann::ordered_json per_topic = nlohmann::ordered_json::object();
  for (const auto& [name, n] : bag.per_topic) per_topic[name] = n;
  log.read = {{"messages", bag.messages},
              {"topics", per_topic},
              {"poses", bag.poses.size()},
              {"odometry_messages", bag.odometry.size()},
              {"goals", bag.goals.size()},
              {"scans", scans->size()},
              {"skipped_wrong_type", bag.wrong_type},
              {"skipped_non_finite", bag.non_finite}};
  return write_import(std::move(log), params, out);
}

}  // namespace

int run_import(int argc, char** argv) {
  const std::string formats = "carmen, rosbag";
  if (argc < 1 || std::string(argv[0]) == "--help" || std::string(argv[0]) == "-h") {
    std::cout << "usage: pss import FORMAT LOG --out DIR [options]   (FORMAT: " << formats
              << "; pss import FORMAT --help)\n\nTurns a real robot's log into a map, a dense "
                 "truth and sync streams for pss evaluate.\n";
    return argc < 1 ? 2 : 0;
  }
  const std::string format = argv[0];
  if (format == "carmen") return import_carmen(argc - 1, argv + 1);
  if (format == "rosbag") return import_rosbag(argc - 1, argv + 1);
  throw Error("unknown log format '" + format + "' (" + formats + ")");
}

}  // namespace pss::cli
