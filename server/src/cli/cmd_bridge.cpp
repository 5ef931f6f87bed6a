// pss bridge: live robots in without custom code (DESIGN.md, "Live robots in: bridges"). Each
// bridge is a client of a PSS server's sync intake: `vda5050` subscribes to a fleet's VDA 5050
// state messages on an MQTT broker, `ros` is a ROS 1 node on a robot's navigation topics. Both
// keep going while the server or the broker is away, and print their counters as JSON lines.
#include <cctype>
#include <csignal>
#include <ctime>
#include <iostream>
#include <mutex>
#include <sstream>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "pss/bridge/mqtt_subscriber.hpp"
#include "pss/bridge/ros_node.hpp"
#include "pss/bridge/vda5050_bridge.hpp"

namespace pss::cli {

namespace {

using namespace pss::bridge;

// the options of both bridges: where the server is and how to reach it
void append_server_options(std::vector<OptionSpec>& specs) {
  specs.push_back({"server", "URL", "the PSS server, http://HOST:PORT (required unless --udp)"});
  specs.push_back({"sync-token", "T",
                   "the server's sync token (default $PSS_SYNC_TOKEN); empty: none, as for a "
                   "server without one"});
  specs.push_back({"udp", "HOST:PORT",
                   "send each sync as a UDP datagram there instead (pss serve --udp-port)"});
  specs.push_back(
      {"status-every", "S", "a status line (JSON) every S seconds, 0 none (default 10)"});
  specs.push_back({"trace", "", "a JSON line on stdout for every sync the server answered"});
}

struct ServerOptions {
  ServerUrl url;
  std::string target;  // where the syncs go, for the log
  SenderOptions sender;
  double status_every = 10.0;
  bool trace = false;
};

ServerOptions server_options(const Args& args) {
  ServerOptions o;
  if (args.has("udp")) {
    o.sender.udp = parse_udp_target(args.string("udp"));
    o.target = "udp://" + args.string("udp");
  } else {
    o.url = parse_server_url(args.string("server"));
    o.target = args.string("server");
  }
  // an empty token is none (--sync-token "$PSS_SYNC_TOKEN" with the variable unset); a server
  // that wants one says so (401), and the bridge says that on stderr
  const char* env = std::getenv("PSS_SYNC_TOKEN");
  const std::string token = args.has("sync-token") ? args.string("sync-token")
                            : env != nullptr       ? env
                                                   : "";
  if (!token.empty()) o.sender.token = token;
  o.status_every = args.number_or("status-every", o.status_every);
  if (!(o.status_every >= 0.0 && o.status_every <= 86400.0))
    throw Error("--status-every must lie in [0, 86400] s");
  o.trace = args.flag("trace");
  return o;
}

// stdout is shared by the status lines and the trace; one line at a time
std::mutex stdout_mutex;

void print_line(const nlohmann::ordered_json& j) {
  const std::lock_guard lock(stdout_mutex);
  std::cout << j.dump() << std::endl;
}

std::string format_seconds(double s) {
  std::ostringstream out;
  out << s;
  return out.str();
}

double wall_clock() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// the answered syncs as trace lines, when asked for
std::function<void(const SyncOutcome&)> tracer(bool trace) {
  if (!trace) return {};
  return [](const SyncOutcome& o) {
    nlohmann::ordered_json j = {
        {"event", "sync"},        {"robot", o.robot},   {"stamp", o.stamp}, {"status", o.status},
        {"accepted", o.accepted}, {"reason", o.reason}, {"t", wall_clock()}};
    if (o.seq) j["seq"] = *o.seq;
    print_line(j);
  };
}

// blocks SIGINT and SIGTERM (for this thread and every thread started after) and returns them
sigset_t block_stop_signals() {
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);
  return stop;
}

// until SIGINT or SIGTERM: `status()` as a line every `every` seconds (never when 0), and
// once more at the end as the event "stopped"; the exit code
template <class Status>
int run_until_stopped(const sigset_t& stop, double every, Status status) {
  timespec period{};
  const double wait = every > 0.0 ? every : 3600.0;
  period.tv_sec = static_cast<time_t>(wait);
  period.tv_nsec = static_cast<long>((wait - static_cast<double>(period.tv_sec)) * 1e9);
  while (sigtimedwait(&stop, nullptr, &period) < 0)
    if (every > 0.0) print_line(status());
  nlohmann::ordered_json last = status();
  last["event"] = "stopped";
  print_line(last);
  return 0;
}

int bridge_vda5050(int argc, char** argv) {
  std::vector<OptionSpec> specs = {
      {"mqtt", "URL", "the broker, mqtt://[USER[:PASSWORD]@]HOST[:PORT] (required)"},
      {"topic", "T", "a subscription, wildcards allowed (repeatable; default uagv/v2/+/+/state)",
       true},
      {"workers", "N", "HTTP connections to the server at once (default 4)"},
  };
  append_server_options(specs);
  const Args args(specs, argc, argv);
  if (args.help()) {
    std::cout << usage(
        "bridge vda5050",
        "--mqtt mqtt://HOST:PORT --server URL [--topic uagv/v2/+/+/state] [--sync-token T]",
        "Subscribes to VDA 5050 state messages (a whole fleet with one wildcard) and sends one\n"
        "sync per message: robot <manufacturer>-<serialNumber> (characters outside\n"
        "[A-Za-z0-9_-] become _), pose = agvPosition (none while positionInitialized is false),\n"
        "velocity = velocity.vx and .omega (0 when absent), goal = nodePosition of the first\n"
        "nodeStates entry that has one, stamp = timestamp (ISO 8601) in Unix seconds, seq =\n"
        "headerId. Bad or partial messages are counted and skipped with their reason. Reconnects\n"
        "to the broker; while the server is down each AGV's newest sync waits and is retried with\n"
        "backoff. Prints a JSON status line every --status-every seconds and at exit.",
        specs);
    return 0;
  }
  const MqttUrl broker = parse_mqtt_url(args.string("mqtt"));
  std::vector<std::string> topics = args.all("topic");
  if (topics.empty()) topics = {"uagv/v2/+/+/state"};
  ServerOptions server = server_options(args);
  server.sender.workers = static_cast<int>(args.integer_or("workers", 4, 1, 64));

  const sigset_t stop = block_stop_signals();
  BridgeLog log("pss bridge vda5050: ");
  SyncSender sender(server.url, server.sender, log, tracer(server.trace));
  Vda5050Bridge bridge(sender, log);
  MqttSubscriber subscriber(
      broker, topics,
      [&](std::string_view topic, std::string_view payload) { bridge.on_state(topic, payload); },
      log);
  auto status = [&] {
    nlohmann::ordered_json j = {{"event", "status"}, {"broker_connected", subscriber.connected()}};
    j.update(bridge.status());
    return j;
  };
  return run_until_stopped(stop, server.status_every, status);
}

// the robot id of a ROS node: its namespace with `/` between parts as `_`, else "ros"
std::string ros_robot_id(const std::string& ns) {
  std::string id;
  for (char c : ns) {
    if (c == '/' && (id.empty() || id.back() == '_')) continue;
    id += std::isalnum(static_cast<unsigned char>(c)) || c == '-' ? c : '_';
  }
  while (!id.empty() && id.back() == '_') id.pop_back();
  if (id.size() > 64) id.resize(64);
  return id.empty() ? "ros" : id;
}

std::vector<OptionSpec> ros_options() {
  std::vector<OptionSpec> specs = {
      {"robot", "ID", "the robot id (default: the node's namespace, else ros)"},
      {"pose", "TOPIC",
       "localisation, geometry_msgs/PoseWithCovarianceStamped (default /amcl_pose)"},
      {"odom", "TOPIC", "odometry, nav_msgs/Odometry (default /odom)"},
      {"goal", "TOPIC",
       "navigation goal, geometry_msgs/PoseStamped (default /move_base/current_goal)"},
      {"period", "S", "seconds between syncs (default 1); a new goal is sent at once"},
  };
  append_server_options(specs);
  return specs;
}

// the node's topics and period, with ROS's own NAME:=VALUE arguments
RosNodeOptions ros_node_options(const Args& args, std::vector<std::string> ros_args) {
  RosNodeOptions o;
  o.pose_topic = args.string_or("pose", o.pose_topic);
  o.odom_topic = args.string_or("odom", o.odom_topic);
  o.goal_topic = args.string_or("goal", o.goal_topic);
  o.period = args.number_or("period", o.period);
  if (!(o.period >= 0.01 && o.period <= 3600.0)) throw Error("--period must lie in [0.01, 3600] s");
  for (const auto* t : {&o.pose_topic, &o.odom_topic, &o.goal_topic})
    if (t->empty()) throw Error("a topic name must not be empty");
  o.ros_args = std::move(ros_args);
  return o;
}

// --robot, when given, checked
std::optional<std::string> robot_option(const Args& args) {
  if (!args.has("robot")) return std::nullopt;
  std::string robot = args.string("robot");
  if (!valid_robot_id(robot))
    throw Error("--robot: '" + robot.substr(0, 80) + "' does not match [A-Za-z0-9_-]{1,64}");
  return robot;
}

// the sync of a sample of the node's topics
SyncMessage sync_of(const RosSample& sample, const std::string& robot, std::uint64_t seq) {
  SyncMessage m;
  m.robot = robot;
  m.stamp = sample.stamp;
  m.seq = seq;
  m.pose = {sample.x, sample.y, sample.theta};
  m.v = sample.v;
  m.omega = sample.omega;
  if (sample.goal) m.goal = Eigen::Vector2d(sample.goal->first, sample.goal->second);
  return m;
}

// the master first: say once that we wait for it; false when told to stop meanwhile
bool wait_for_master(BridgeLog& log, const sigset_t& stop) {
  if (RosNode::master_reachable()) return true;
  log.line("waiting for the ROS master at " + RosNode::master_uri() + " (ROS_MASTER_URI)");
  const timespec second{1, 0};
  while (!RosNode::master_reachable())
    if (sigtimedwait(&stop, nullptr, &second) >= 0) return false;
  return true;
}

// the node's topics as resolved in its namespace: "a, b, c"
std::string topic_list(const RosNode& node) {
  std::string topics;
  const nlohmann::ordered_json started = node.status();
  for (const auto& [name, _] : started["topics"].items())
    topics += (topics.empty() ? "" : ", ") + name;
  return topics;
}

int bridge_ros(int argc, char** argv) {
  // NAME:=VALUE arguments (remappings, __ns, __name) are ROS's
  std::vector<std::string> ros_args;
  std::vector<char*> ours;
  for (int i = 0; i < argc; ++i) {
    if (std::string(argv[i]).find(":=") != std::string::npos)
      ros_args.push_back(argv[i]);
    else
      ours.push_back(argv[i]);
  }
  const std::vector<OptionSpec> specs = ros_options();
  const Args args(specs, static_cast<int>(ours.size()), ours.data());
  if (args.help()) {
    std::cout << usage(
        "bridge ros",
        "--server URL [--robot ID] [--sync-token T] [--pose /amcl_pose] [--odom /odom] [--goal "
        "/move_base/current_goal] [--period 1] [NAME:=VALUE ...]",
        "A ROS 1 node (ROS_MASTER_URI as usual; remappings and __ns:= are passed to ROS) that\n"
        "sends one sync every period and at once on a new goal: pose = the newest localisation\n"
        "pose (map frame, yaw from the quaternion), velocity = the newest odometry twist (v =\n"
        "linear.x, omega = angular.z), goal = the newest goal, stamp = the pose's ROS time; when\n"
        "newer odometry has come, the pose is carried forward by the odometry's motion since\n"
        "and stamped with the odometry's time (map -> odom -> base_link, as tf chains them).\n"
        "Says which topic it has not heard from. While the server is down the newest sync\n"
        "waits and is retried with backoff. Prints a JSON status line every --status-every s.",
        specs);
    return 0;
  }
  ServerOptions server = server_options(args);
  server.sender.workers = 1;  // one robot: one connection keeps its syncs in order
  const RosNodeOptions node_options = ros_node_options(args, std::move(ros_args));
  const std::optional<std::string> robot = robot_option(args);

  const sigset_t stop = block_stop_signals();
  BridgeLog log("pss bridge ros: ");
  SyncSender sender(server.url, server.sender, log, tracer(server.trace));
  std::string id;
  std::uint64_t seq = 0;
  RosNode node(
      node_options, [&](const RosSample& sample) { sender.send(sync_of(sample, id, ++seq)); }, log);
  id = robot ? *robot : ros_robot_id(RosNode::ns());

  if (!wait_for_master(log, stop)) return 0;
  node.start();
  log.line("robot " + id + " from " + topic_list(node) + " every " +
           format_seconds(node_options.period) + " s to " + server.target);
  auto status = [&] {
    nlohmann::ordered_json j = {{"event", "status"}, {"robot", id}};
    j.update(node.status());
    j["sender"] = to_json(sender.counters());
    return j;
  };
  return run_until_stopped(stop, server.status_every, status);
}

}  // namespace

int run_bridge(int argc, char** argv) {
  const std::string kinds = "vda5050, ros";
  if (argc < 1 || std::string(argv[0]) == "--help" || std::string(argv[0]) == "-h") {
    std::cout << "usage: pss bridge KIND [options]   (KIND: " << kinds
              << "; pss bridge KIND --help)\n\nFeeds a PSS server with live robots: a VDA 5050 "
                 "fleet over MQTT, or a ROS 1 robot.\n";
    return argc < 1 ? 2 : 0;
  }
  const std::string kind = argv[0];
  if (kind == "vda5050") return bridge_vda5050(argc - 1, argv + 1);
  if (kind == "ros") return bridge_ros(argc - 1, argv + 1);
  throw Error("unknown bridge '" + kind + "' (" + kinds + ")");
}

}  // namespace pss::cli
