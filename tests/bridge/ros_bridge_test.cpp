// `pss bridge ros` end to end: roscore on a private port, `pss serve` and the bridge as
// processes, this test a ROS node publishing a robot's localisation, odometry (10 Hz, as a base
// driver does) and goals. The server's robots and state show the robot with its goal; a new goal
// is sent at once; the server stopped and started again: syncs resume; a topic nobody publishes
// is named. Skipped (with a message) where roscore is not installed. C++17, like ROS 1's headers.
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <atomic>
#include <cmath>
#include <cstdlib>

#include "bridge/processes.hpp"
#include "gtest/gtest.h"

namespace pss {
namespace {

using nlohmann::json;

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

}  // namespace
}  // namespace pss
