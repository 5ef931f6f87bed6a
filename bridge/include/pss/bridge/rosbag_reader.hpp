// The topics of a recorded ROS 1 bag that `pss import rosbag` turns into the files of
// `pss import carmen` (DESIGN.md, "Real robot logs"): the localisation poses (the truth's knots),
// the odometry (which shapes the truth between them), the navigation goals and the laser scans
// (for the map), each as plain data stamped with the message's header time (the bag's record
// time where a header has none). Read with Debian's rosbag storage; C++17, like ROS 1's headers.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace pss::bridge {

struct BagTopics {
  std::string pose = "/amcl_pose";  // geometry_msgs/PoseWithCovarianceStamped (or PoseStamped)
  std::string odom = "/odom";       // nav_msgs/Odometry
  std::string goal = "/move_base/current_goal";  // geometry_msgs/PoseStamped
  std::string scan = "/scan";                    // sensor_msgs/LaserScan
};

struct BagPose {
  double t = 0.0;
  double x = 0.0, y = 0.0, theta = 0.0;
};

struct BagScan {
  double t = 0.0;
  double angle_min = 0.0, angle_increment = 0.0, range_max = 0.0;
  std::vector<float> ranges;
};

struct BagContents {
  std::vector<BagPose> poses, odometry, goals;  // in the order recorded
  std::vector<BagScan> scans;
  std::size_t messages = 0;                      // in the bag, all topics
  std::map<std::string, std::size_t> per_topic;  // of the four topics, those found
  std::size_t wrong_type = 0;                    // messages on them of another type, skipped
  std::size_t non_finite = 0;                    // messages with a NaN or infinite pose, skipped
};

// an unreadable bag, or one without the pose topic; the message names the file
class BagError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

BagContents read_rosbag(const std::filesystem::path& bag, const BagTopics& topics);

}  // namespace pss::bridge
