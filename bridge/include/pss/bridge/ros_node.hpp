// The ROS 1 node of `pss bridge ros` (DESIGN.md, "Live robots in: bridges"): subscribes to the
// localisation pose (geometry_msgs/PoseWithCovarianceStamped), the odometry (nav_msgs/Odometry)
// and the navigation goal (geometry_msgs/PoseStamped); every `period` seconds, and at once when
// a goal arrives, hands the sample of ros_sync.hpp to `send` (on the node's callback thread). A
// sample no newer than the one sent before is not sent again, unless a goal came: then it is
// stamped 1 us after the one before, so that the server takes it. C++17: ROS 1's message headers
// compile only as such.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pss/bridge/bridge_log.hpp"
#include "pss/bridge/ros_sync.hpp"

namespace pss::bridge {

struct RosNodeOptions {
  std::string pose_topic = "/amcl_pose";
  std::string odom_topic = "/odom";
  std::string goal_topic = "/move_base/current_goal";
  double period = 1.0;                // s between syncs
  std::vector<std::string> ros_args;  // remappings and the like (NAME:=VALUE), for ros::init
};

class RosNode {
 public:
  using Send = std::function<void(const RosSample&)>;

  // ros::init (ROS_MASTER_URI as usual; ours handles SIGINT); contacts no master yet
  RosNode(RosNodeOptions options, Send send, BridgeLog& log);
  ~RosNode();  // leaves the ROS graph
  RosNode(const RosNode&) = delete;
  RosNode& operator=(const RosNode&) = delete;

  static bool master_reachable();
  static std::string master_uri();
  // the node's namespace ("/" at the top), known after construction
  static std::string ns();

  // subscribes and starts the timer and the callback thread; needs the master
  void start();
  // {"node", "topics": {name: {"type", "messages", "silent"}}, "samples": {..}}
  nlohmann::ordered_json status() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pss::bridge
