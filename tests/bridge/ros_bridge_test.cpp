// `pss bridge ros` end to end: roscore on a private port, `pss serve` and the bridge as
// processes, this test a ROS node publishing a robot's localisation, odometry (10 Hz, as a base
// driver does) and goals. The server's robots and state show the robot with its goal; a new goal
// is sent at once; the server stopped and started again: syncs resume; a topic nobody publishes
// is named; a sync every period while only the clock moves, none while nothing does; the syncs by
// UDP; the ROS package samples/ros/pss_bridge under rosrun and roslaunch. Skipped (with a message)
// where roscore (rosrun, roslaunch) is not installed. C++17, like ROS 1's headers.
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <regex>

#include "bridge/processes.hpp"
#include "gtest/gtest.h"

namespace pss {
namespace {

using nlohmann::json;

// the robot's syncs as the server keeps them (GET /api/v1/robots/ID/syncs, NDJSON), oldest first
std::vector<json> server_syncs(int port, const std::string& robot) {
  std::vector<json> out;
  std::istringstream in(test::get_text(port, "/api/v1/robots/" + robot + "/syncs").value_or(""));
  for (std::string line; std::getline(in, line);)
    if (auto j = json::parse(line, nullptr, false); j.is_object()) out.push_back(j);
  return out;
}

// a counter of the server's /metrics: the number after `series ` (0 when absent)
double metric(int port, const std::string& series) {
  const std::string text = test::get_text(port, "/metrics").value_or("");
  const auto at = text.find("\n" + series + " ");
  return at == std::string::npos ? 0.0 : std::atof(text.c_str() + at + series.size() + 2);
}

// whether the process `pid` is still there (a zombie nobody reaps counts as gone)
bool alive(pid_t pid) {
  if (::kill(pid, 0) != 0 && errno == ESRCH) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto paren = text.rfind(')');
  return paren != std::string::npos && paren + 2 < text.size() && text[paren + 2] != 'Z';
}

// the environment that makes samples/ros/pss_bridge a package rosrun and roslaunch find, running
// the pss under test
std::vector<std::string> package_env() {
  const char* path = std::getenv("ROS_PACKAGE_PATH");
  std::string packages = std::string(PSS_SAMPLES_DIR) + "/ros";
  if (path != nullptr && *path != '\0') packages += std::string(":") + path;
  return {"ROS_PACKAGE_PATH=" + packages, std::string("PSS_BINARY=") + PSS_BINARY};
}

class RosBridgeTest : public ::testing::Test {
 protected:
  // one private master and one ROS client for all the tests of the process (roscpp cannot be
  // initialised twice)
  static void SetUpTestSuite() {
    if (!test::on_path("roscore")) return;
    master_port_ = test::free_port();
    const std::string uri = "http://127.0.0.1:" + std::to_string(master_port_);
    ::setenv("ROS_MASTER_URI", uri.c_str(), 1);
    ::setenv("ROS_IP", "127.0.0.1", 1);  // everything on loopback
    ::unsetenv("ROS_HOSTNAME");
    ::setenv("ROS_HOME", test::output_dir().c_str(), 1);  // roscore's logs
    master_ = new test::Process(
        "roscore", std::vector<std::string>{"roscore", "-p", std::to_string(master_port_)});
    if (!test::wait_for([] { return test::listening(master_port_); }, 60.0)) return;
    int argc = 1;
    char name[] = "ros_bridge_test";
    char* argv[] = {name, nullptr};
    ros::init(argc, argv, "ros_bridge_test",
              ros::init_options::AnonymousName | ros::init_options::NoSigintHandler);
    if (!test::wait_for([] { return ros::master::check(); }, 30.0)) return;
    node_ = new ros::NodeHandle();
  }
  static void TearDownTestSuite() {
    delete node_;
    node_ = nullptr;
    if (ros::isInitialized()) ros::shutdown();
    // roslaunch stops rosmaster and rosout on SIGINT (they run in sessions of their own, which
    // a signal to roscore's process group does not reach)
    if (master_ != nullptr) master_->stop(SIGINT);
    delete master_;
    master_ = nullptr;
  }

  void SetUp() override {
    if (!test::on_path("roscore"))
      GTEST_SKIP() << "roscore not installed (scripts/setup.sh installs ros-core)";
    ASSERT_NE(node_, nullptr) << "roscore did not start: " << master_->err();
    pose_ = node_->advertise<geometry_msgs::PoseWithCovarianceStamped>("/amcl_pose", 1, true);
    odom_ = node_->advertise<nav_msgs::Odometry>("/odom", 10);
    goal_ = node_->advertise<geometry_msgs::PoseStamped>("/move_base/current_goal", 1, true);
    server_port_ = test::free_port();
    server_ = test::start_serve("ros_serve", server_port_, serve_args());
    ASSERT_TRUE(server_->running()) << server_->err();
  }
  void TearDown() override {
    stop_odometry_ = true;
    if (odometry_.joinable()) odometry_.join();
    bridge_.reset();
    pose_.shutdown();
    odom_.shutdown();
    goal_.shutdown();
  }

  std::vector<std::string> serve_args() const {
    return {"--world", test::office_manifest().string(), "--sync-token", "tok"};
  }

  void start_bridge(const std::vector<std::string>& extra) {
    std::vector<std::string> argv = {PSS_BINARY,
                                     "bridge",
                                     "ros",
                                     "--server",
                                     "http://127.0.0.1:" + std::to_string(server_port_),
                                     "--sync-token",
                                     "tok",
                                     "--status-every",
                                     "0.1"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    bridge_ = std::make_unique<test::Process>("ros_bridge", argv);
  }
  json status() const { return test::last_event(bridge_->out(), "status"); }

  // the robot's localisation at `stamp` (quaternion of the heading), latched
  void publish_pose(double stamp, double x, double y, double theta) {
    geometry_msgs::PoseWithCovarianceStamped m;
    m.header.stamp = ros::Time(stamp);
    m.header.frame_id = "map";
    m.pose.pose.position.x = x;
    m.pose.pose.position.y = y;
    m.pose.pose.orientation.z = std::sin(theta / 2);
    m.pose.pose.orientation.w = std::cos(theta / 2);
    pose_.publish(m);
  }
  void publish_goal(double x, double y) {
    geometry_msgs::PoseStamped m;
    m.header.stamp = ros::Time::now();
    m.header.frame_id = "map";
    m.pose.position.x = x;
    m.pose.position.y = y;
    m.pose.orientation.w = 1.0;
    goal_.publish(m);
  }
  // odometry at 10 Hz, stamped now: a robot standing still in its odometry frame, whose wheels
  // say 0.25 m/s (the twist is what the sync's velocity takes; the pose, unchanged, adds no
  // motion to the localisation)
  void start_odometry() {
    odometry_ = std::thread([this] {
      while (!stop_odometry_) {
        nav_msgs::Odometry m;
        m.header.stamp = ros::Time::now();
        m.header.frame_id = "odom";
        m.pose.pose.orientation.w = 1.0;
        m.twist.twist.linear.x = 0.25;
        m.twist.twist.angular.z = -0.1;
        odom_.publish(m);
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    });
  }
  // the bridge subscribed to all three topics
  bool subscribed() {
    return test::wait_for(
        [&] {
          return pose_.getNumSubscribers() > 0 && odom_.getNumSubscribers() > 0 &&
                 goal_.getNumSubscribers() > 0;
        },
        30.0);
  }
  // the goal the server's robot entry shows, or nothing
  std::optional<std::pair<double, double>> server_goal(const std::string& robot) {
    const json r = test::robot_entry(server_port_, robot);
    if (r.is_null() || !r["sync"].contains("goal")) return std::nullopt;
    return std::make_pair(r["sync"]["goal"]["x"].get<double>(),
                          r["sync"]["goal"]["y"].get<double>());
  }

  static inline int master_port_ = 0;
  static inline test::Process* master_ = nullptr;
  static inline ros::NodeHandle* node_ = nullptr;
  int server_port_ = 0;
  std::unique_ptr<test::Process> server_, bridge_;
  ros::Publisher pose_, odom_, goal_;
  std::thread odometry_;
  std::atomic<bool> stop_odometry_{false};
};

TEST_F(RosBridgeTest, TheRobotReachesTheServerWithItsGoalAndSyncsResumeAfterARestart) {
  // a long period: what arrives sooner than it came at once
  start_bridge({"--robot", "rhino", "--period", "4"});
  ASSERT_TRUE(subscribed()) << bridge_->err();
  start_odometry();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double pose_stamp = ros::Time::now().toSec() - 0.1;  // odometry covers it
  publish_pose(pose_stamp, 3.0, 2.0, 0.5);
  publish_goal(8.0, 2.5);

  // the robot, with its pose, speed and goal
  ASSERT_TRUE(test::wait_for([&] { return server_goal("rhino").has_value(); }, 10.0))
      << bridge_->err();
  const json r = test::robot_entry(server_port_, "rhino");
  const json& sync = r["sync"];
  // carried forward by odometry that did not move: the localisation itself, up to rounding
  EXPECT_NEAR(sync["pose"]["x"].get<double>(), 3.0, 1e-9);
  EXPECT_NEAR(sync["pose"]["y"].get<double>(), 2.0, 1e-9);
  EXPECT_NEAR(sync["pose"]["theta"].get<double>(), 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(sync["velocity"]["v"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(sync["velocity"]["omega"].get<double>(), -0.1);
  EXPECT_DOUBLE_EQ(sync["goal"]["x"].get<double>(), 8.0);
  // stamped with the odometry's time, which is not older than the pose's
  EXPECT_GE(sync["stamp"].get<double>(), pose_stamp);
  // and the server predicts it from there
  char query[128];
  std::snprintf(query, sizeof query, "/api/v1/robots/rhino/state?t=%.17g",
                sync["stamp"].get<double>());
  const auto state = test::get_json(server_port_, query);
  ASSERT_TRUE(state);
  // the state at the sync's own stamp is the sync's pose, up to the doubles' rounding
  EXPECT_NEAR((*state)["x"].get<double>(), 3.0, 1e-9);
  EXPECT_NEAR((*state)["y"].get<double>(), 2.0, 1e-9);

  // a new goal goes at once: within half the 4 s period, which a periodic sync could not do
  // (half, not less: a loaded machine delays the callbacks and the request)
  const auto asked = std::chrono::steady_clock::now();
  publish_goal(12.0, 4.5);
  ASSERT_TRUE(test::wait_for(
      [&] {
        const auto g = server_goal("rhino");
        return g && g->first == 12.0;
      },
      10.0));
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - asked).count();
  EXPECT_LT(took, 2.0);
  // the status line comes every 0.1 s: it may follow the sync
  EXPECT_TRUE(test::wait_for([&] { return status()["samples"].value("on_goal", 0) >= 2; }, 5.0));
  // no sync was dropped as a duplicate: a goal that comes before newer odometry is stamped after
  // the sync before
  EXPECT_EQ(status()["sender"].value("dropped", -1), 0);

  // the server goes away: the bridge counts what it could not send and keeps going
  server_->stop(SIGKILL);
  ASSERT_TRUE(test::wait_for([&] { return status()["sender"].value("failed", 0) > 0; }, 20.0))
      << bridge_->out();
  EXPECT_TRUE(bridge_->running());
  EXPECT_NE(bridge_->err().find("unreachable"), std::string::npos) << bridge_->err();
  // and back (a new server without a data dir knows no robot): syncs resume
  server_ = test::start_serve("ros_serve_again", server_port_, serve_args());
  ASSERT_TRUE(server_->running());
  ASSERT_TRUE(test::wait_for([&] { return server_goal("rhino").has_value(); }, 20.0))
      << bridge_->err();
  EXPECT_EQ(server_goal("rhino")->first, 12.0);
  EXPECT_NE(bridge_->err().find("reachable again"), std::string::npos) << bridge_->err();
}

TEST_F(RosBridgeTest, SaysWhichTopicItHasNotHeardFromAndTakesItsIdFromTheNamespace) {
  // the odometry remapped to a topic nobody publishes; the node in namespace /robot7
  start_bridge({"--period", "0.5", "--odom", "silent_odom", "__ns:=/robot7"});
  ASSERT_TRUE(test::wait_for([&] { return pose_.getNumSubscribers() > 0; }, 30.0))
      << bridge_->err();
  publish_pose(ros::Time::now().toSec(), 1.0, 1.0, 0.0);
  // silent after 5 s (the least the node waits); well within 20 s
  ASSERT_TRUE(test::wait_for(
      [&] { return bridge_->err().find("no message on /robot7/silent_odom") != std::string::npos; },
      20.0))
      << bridge_->err();
  // the pose alone is enough for a sync (velocity 0); the robot is named by the namespace
  ASSERT_TRUE(
      test::wait_for([&] { return !test::robot_entry(server_port_, "robot7").is_null(); }, 10.0))
      << bridge_->err();
  EXPECT_EQ(test::robot_entry(server_port_, "robot7")["sync"]["velocity"]["v"], 0.0);
  // the status line (every 0.1 s) says so too, once it follows the warning
  EXPECT_TRUE(test::wait_for(
      [&] { return status()["topics"]["/robot7/silent_odom"].value("silent", false); }, 5.0));
}

TEST_F(RosBridgeTest, SendsASyncEveryPeriodWhileOnlyTheClockMovesAndNoneWhileNothingDoes) {
  // a robot standing still: one pose, odometry at 10 Hz with the same twist, no goal
  start_bridge({"--robot", "steady", "--period", "0.5"});
  ASSERT_TRUE(subscribed()) << bridge_->err();
  start_odometry();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  publish_pose(ros::Time::now().toSec() - 0.1, 2.0, 3.0, 0.0);

  // the first pose goes at once, then one sync per timer tick: 1 + 6
  ASSERT_TRUE(
      test::wait_for([&] { return server_syncs(server_port_, "steady").size() >= 7; }, 20.0))
      << bridge_->err();
  const std::vector<json> syncs = server_syncs(server_port_, "steady");
  std::vector<double> gaps;
  for (std::size_t i = 0; i < syncs.size(); ++i) {
    // each one a new sync of the bridge (seq counts those sent), none a resend
    EXPECT_EQ(syncs[i].value("seq", 0u), i + 1);
    EXPECT_NEAR(syncs[i]["pose"]["x"].get<double>(), 2.0, 1e-9);
    EXPECT_DOUBLE_EQ(syncs[i]["velocity"]["v"].get<double>(), 0.25);
    EXPECT_FALSE(syncs[i].contains("goal"));
    // the ticks' syncs: the first went with the pose, at any phase of the timer
    if (i >= 2)
      gaps.push_back(syncs[i]["stamp"].get<double>() - syncs[i - 1]["stamp"].get<double>());
  }
  // none of them sent again, refused or dropped: periodic sends, not retries
  const json sender = status()["sender"];
  EXPECT_EQ(sender.value("failed", -1), 0) << sender;
  EXPECT_EQ(sender.value("dropped", -1), 0) << sender;
  EXPECT_EQ(status()["samples"].value("on_goal", -1), 0);
  // A sync's stamp is the newest odometry's at the tick: 0 to 0.1 s (the odometry's interval)
  // behind it, more when the machine is loaded; a late tick does not move the next (roscpp keeps
  // the timer's schedule), so it makes one gap longer and the next shorter. The median of the gaps
  // and their mean (the span over the count, off only by the two ends' lags) are the period
  // within 0.1 s: a sync per odometry message (0.1 s) or every other tick (1 s) is far outside.
  // No gap reaches three periods (a timer stalled for two ticks; one tick may come late enough
  // on a loaded machine to look missed).
  ASSERT_GE(gaps.size(), 5u);
  std::vector<double> sorted = gaps;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  const double mean = (syncs.back()["stamp"].get<double>() - syncs[1]["stamp"].get<double>()) /
                      static_cast<double>(gaps.size());
  EXPECT_NEAR(median, 0.5, 0.1) << ::testing::PrintToString(gaps);
  EXPECT_NEAR(mean, 0.5, 0.1) << ::testing::PrintToString(gaps);
  EXPECT_LT(sorted.back(), 1.5) << ::testing::PrintToString(gaps);

  // the odometry stops: nothing newer to say, so the ticks send nothing (counted as unchanged).
  // First a tick that found nothing new (the last odometry's sync made before it) and nothing
  // left to send (that sync answered): 10 s allowed, for a loaded machine.
  const int before = status()["samples"].value("unchanged", 0);
  stop_odometry_ = true;
  odometry_.join();
  ASSERT_TRUE(test::wait_for(
      [&] {
        const json s = status();
        return s["samples"].value("unchanged", 0) > before && s["sender"].value("pending", 1) == 0;
      },
      10.0));
  const std::size_t sent = server_syncs(server_port_, "steady").size();
  const int unchanged = status()["samples"].value("unchanged", 0);
  // three ticks (1.5 s; 10 s allowed, for a loaded machine), and still the syncs there were
  EXPECT_TRUE(test::wait_for(
      [&] { return status()["samples"].value("unchanged", 0) >= unchanged + 3; }, 10.0));
  EXPECT_EQ(server_syncs(server_port_, "steady").size(), sent);
  EXPECT_TRUE(bridge_->running());
}

TEST_F(RosBridgeTest, SyncsGoByUdpWhenAsked) {
  // a server with a UDP intake, and the bridge sending there instead of by HTTP
  const int http_port = test::free_port();
  const int udp_port = test::free_port(SOCK_DGRAM);
  auto server = test::start_udp_serve("ros_serve_udp", http_port, udp_port);
  ASSERT_TRUE(server->running()) << server->err();
  bridge_ = std::make_unique<test::Process>(
      "ros_bridge_udp",
      std::vector<std::string>{PSS_BINARY, "bridge", "ros", "--udp",
                               "127.0.0.1:" + std::to_string(udp_port), "--sync-token", "tok",
                               "--robot", "udpbot", "--period", "4", "--status-every", "0.1"});
  ASSERT_TRUE(subscribed()) << bridge_->err();
  start_odometry();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  publish_pose(ros::Time::now().toSec() - 0.1, 5.0, 2.0, 0.25);
  publish_goal(9.0, 3.0);

  const auto goal = [&]() -> std::optional<double> {
    const json r = test::robot_entry(http_port, "udpbot");
    if (r.is_null() || !r["sync"].contains("goal")) return std::nullopt;
    return r["sync"]["goal"]["x"].get<double>();
  };
  ASSERT_TRUE(test::wait_for([&] { return goal() == 9.0; }, 10.0)) << bridge_->err();
  const json sync = test::robot_entry(http_port, "udpbot")["sync"];
  EXPECT_NEAR(sync["pose"]["x"].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(sync["pose"]["theta"].get<double>(), 0.25, 1e-9);
  EXPECT_DOUBLE_EQ(sync["velocity"]["v"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(sync["goal"]["y"].get<double>(), 3.0);
  // a new goal at once by UDP too: within half the 4 s period (as over HTTP: a loaded machine
  // delays the callbacks and the datagram)
  const auto asked = std::chrono::steady_clock::now();
  publish_goal(11.0, 1.0);
  ASSERT_TRUE(test::wait_for([&] { return goal() == 11.0; }, 10.0)) << bridge_->err();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - asked).count(), 2.0);
  // they came as datagrams (with the token: none refused), none by HTTP
  EXPECT_GE(metric(http_port, R"(pss_syncs_total{transport="udp",outcome="accepted"})"), 2.0);
  EXPECT_EQ(metric(http_port, R"(pss_syncs_total{transport="udp",outcome="refused"})"), 0.0);
  EXPECT_EQ(metric(http_port, R"(pss_syncs_total{transport="http",outcome="accepted"})"), 0.0);
  EXPECT_EQ(status()["sender"].value("failed", -1), 0);
}

TEST_F(RosBridgeTest, RunsAsTheRosPackageWithRosrunNamedByItsNamespace) {
  if (!test::on_path("rosrun"))
    GTEST_SKIP() << "rosrun not installed (scripts/setup.sh installs rosbash)";
  // the README's line: samples/ros on ROS_PACKAGE_PATH, the robot id from __ns
  bridge_ = std::make_unique<test::Process>(
      "rosrun",
      std::vector<std::string>{"rosrun", "pss_bridge", "pss_bridge", "--server",
                               "http://127.0.0.1:" + std::to_string(server_port_), "--sync-token",
                               "tok", "--period", "0.5", "--status-every", "0.1",
                               "__ns:=rosrun_bot"},
      package_env());
  ASSERT_TRUE(subscribed()) << bridge_->out() << bridge_->err();
  start_odometry();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  publish_pose(ros::Time::now().toSec() - 0.1, 4.0, 1.0, 0.0);
  publish_goal(6.0, 1.5);
  ASSERT_TRUE(test::wait_for([&] { return server_goal("rosrun_bot").has_value(); }, 10.0))
      << bridge_->err();
  EXPECT_EQ(*server_goal("rosrun_bot"), std::make_pair(6.0, 1.5));
  EXPECT_NEAR(test::robot_entry(server_port_, "rosrun_bot")["sync"]["pose"]["x"].get<double>(), 4.0,
              1e-9);
  EXPECT_TRUE(
      test::wait_for([&] { return status().value("node", "") == "/rosrun_bot/pss_bridge"; }, 5.0))
      << status();
}

TEST_F(RosBridgeTest, RunsWithRoslaunchOnTheSuitesMasterAndStopsWithIt) {
  if (!test::on_path("roslaunch"))
    GTEST_SKIP() << "roslaunch not installed (scripts/setup.sh installs ros-core)";
  // the README's line; --wait: on the master of ROS_MASTER_URI (the suite's), never one of its
  // own; the token by the launch's env (the server refuses syncs without it)
  auto launch = std::make_unique<test::Process>(
      "roslaunch",
      std::vector<std::string>{
          "roslaunch", "--wait", "--skip-log-check", "pss_bridge", "bridge.launch",
          "server:=http://127.0.0.1:" + std::to_string(server_port_), "token:=tok", "period:=0.5"},
      package_env());
  // roslaunch starts the node in a session of its own, which a signal to roslaunch's process
  // group does not reach: roslaunch stops it on SIGINT, and should this test stop early, the
  // node is stopped by its pid (from roslaunch's "started with pid [N]")
  pid_t node = -1;
  const auto node_pid = [&] {
    std::smatch m;
    const std::string out = launch->out();
    if (node < 0 &&
        std::regex_search(out, m, std::regex(R"(pss_bridge-1\]: started with pid \[(\d+)\])")))
      node = static_cast<pid_t>(std::stol(m[1]));
    return node;
  };
  struct Stop {
    std::function<void()> f;
    ~Stop() { f(); }
  } stop{[&] {
    if (launch) launch->stop(SIGINT);
    if (node_pid() > 0 && alive(node)) ::kill(node, SIGKILL);
  }};
  ASSERT_TRUE(subscribed()) << launch->out() << launch->err();
  ASSERT_GT(node_pid(), 0) << launch->out();
  const std::string master = "http://127.0.0.1:" + std::to_string(master_port_);
  EXPECT_NE(launch->out().find("ROS_MASTER_URI=" + master), std::string::npos) << launch->out();
  EXPECT_EQ(launch->out().find("auto-starting new master"), std::string::npos) << launch->out();

  start_odometry();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  publish_pose(ros::Time::now().toSec() - 0.1, 7.0, 2.0, 0.0);
  publish_goal(9.0, 2.0);
  // in the root namespace: robot "ros"
  ASSERT_TRUE(test::wait_for([&] { return server_goal("ros").has_value(); }, 10.0))
      << launch->out() << launch->err();
  EXPECT_EQ(*server_goal("ros"), std::make_pair(9.0, 2.0));

  // stopped: roslaunch, then the node it started (the bridge's last status line says so)
  const int code = launch->stop(SIGINT);
  EXPECT_EQ(code, 0) << launch->out() << launch->err();
  EXPECT_TRUE(test::wait_for([&] { return !alive(node); }, 5.0));
  EXPECT_FALSE(test::last_event(launch->out(), "stopped").empty()) << launch->out();
  // and gone from the master: nobody subscribes to the pose any more
  EXPECT_TRUE(test::wait_for([&] { return pose_.getNumSubscribers() == 0; }, 10.0));
}

}  // namespace
}  // namespace pss
