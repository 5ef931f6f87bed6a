// What `pss bridge ros` sends, without ROS: the newest localisation pose, odometry and goal it
// heard become one sync sample; and which of its topics it has not heard from. The ROS node
// (ros_node.hpp) feeds these from its subscriptions. C++17 and free of the predictor's headers,
// because ROS 1's message headers compile only as C++17.
//
// The sample's pose is the localisation pose (`/amcl_pose`, the map frame), its stamp the pose's
// ROS time. When odometry newer than the pose has come, the pose is carried forward by the
// odometry's motion since the pose's stamp and stamped with the odometry's time — the chain
// map -> odom -> base_link that tf makes of the same two sources — so that a sync is as recent
// as what the robot knows (AMCL publishes only after the robot has moved some way, and a sync
// with the stamp of the one before it would be dropped as a duplicate). Its velocity is the
// newest odometry twist (v = linear.x, omega = angular.z), its goal the newest goal.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

namespace pss::bridge {

// the heading (rotation about z) of a unit quaternion, radians in [-pi, pi]
double yaw_from_quaternion(double x, double y, double z, double w);

struct RosSample {
  double stamp = 0.0;  // robot time (ROS time), s
  double x = 0.0, y = 0.0, theta = 0.0;
  double v = 0.0, omega = 0.0;
  std::optional<std::pair<double, double>> goal;
  double pose_stamp = 0.0;    // the localisation pose's own stamp
  bool carried = false;       // the pose was carried forward by the odometry
  bool has_odometry = false;  // v and omega come from odometry (else 0)
};

class RosSyncState {
 public:
  void pose(double t, double x, double y, double theta);
  void odometry(double t, double x, double y, double theta, double v, double omega);
  void goal(double x, double y);
  // the sync to send now; nothing before the first pose
  std::optional<RosSample> sample() const;

  // odometry older than this before the newest is forgotten
  static constexpr double kOdometryWindow = 30.0;  // s

 private:
  struct Odom {
    double t, x, y, theta, v, omega;
  };
  std::optional<Odom> odometry_at(double t) const;  // interpolated; nothing outside the window
  bool has_pose_ = false;
  double pose_t_ = 0.0, pose_x_ = 0.0, pose_y_ = 0.0, pose_theta_ = 0.0;
  std::deque<Odom> odometry_;
  std::optional<std::pair<double, double>> goal_;
};

// Which topics have been heard from, for the node's warnings: a topic that has sent nothing
// `quiet` seconds after the start, or (a steady one: poses, odometry) nothing for `quiet` seconds
// since its last message, is silent; each change is said once, a steady topic's first messages
// after a silent start as the first (not "again": nothing came before). Goals are events, not a
// stream: only a goal topic that has said nothing yet is worth a line.
class TopicWatch {
 public:
  struct Topic {
    std::string name, type;
    bool steady = true;
    std::uint64_t messages = 0;
    double first = 0.0, last = 0.0;  // when first and last heard (the watch's clock), 0 never
    bool silent = false;
    std::uint64_t messages_before_silence = 0;  // when it last went silent
  };

  TopicWatch(double start, double quiet) : start_(start), quiet_(quiet) {}
  std::size_t add(std::string name, std::string type, bool steady = true);
  void heard(std::size_t topic, double now);
  // the lines to say at `now`: topics that went silent or came back since the last check
  std::vector<std::string> check(double now);
  const std::vector<Topic>& topics() const { return topics_; }

 private:
  double start_, quiet_;
  std::vector<Topic> topics_;
};

}  // namespace pss::bridge
