#include "pss/bridge/rosbag_reader.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/LaserScan.h>

#include <cmath>

#include "pss/bridge/ros_sync.hpp"

namespace pss::bridge {

namespace {

// the header's stamp, or the record time when the header has none
double stamp_of(const ros::Time& header, const rosbag::MessageInstance& m) {
  return header.isZero() ? m.getTime().toSec() : header.toSec();
}

BagPose pose_of(double t, const geometry_msgs::Pose& p) {
  return {t, p.position.x, p.position.y,
          yaw_from_quaternion(p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)};
}

bool finite(const BagPose& p) {
  return std::isfinite(p.t) && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta);
}

}  // namespace

BagContents read_rosbag(const std::filesystem::path& path, const BagTopics& topics) {
  const std::string name = path.string();
  if (!std::filesystem::is_regular_file(path)) throw BagError(name + ": no such file");
  rosbag::Bag bag;
  BagContents out;
  try {
    bag.open(name, rosbag::bagmode::Read);
    rosbag::View all(bag);
    out.messages = all.size();
    rosbag::View view(bag,
                      rosbag::TopicQuery({topics.pose, topics.odom, topics.goal, topics.scan}));
    for (const rosbag::MessageInstance& m : view) {
      const std::string& topic = m.getTopic();
      ++out.per_topic[topic];
      auto keep = [&](std::vector<BagPose>& into, const BagPose& p) {
        if (finite(p))
          into.push_back(p);
        else
          ++out.non_finite;
      };
      if (topic == topics.pose) {
        if (const auto p = m.instantiate<geometry_msgs::PoseWithCovarianceStamped>())
          keep(out.poses, pose_of(stamp_of(p->header.stamp, m), p->pose.pose));
        else if (const auto q = m.instantiate<geometry_msgs::PoseStamped>())
          keep(out.poses, pose_of(stamp_of(q->header.stamp, m), q->pose));
        else
          ++out.wrong_type;
      } else if (topic == topics.odom) {
        if (const auto o = m.instantiate<nav_msgs::Odometry>())
          keep(out.odometry, pose_of(stamp_of(o->header.stamp, m), o->pose.pose));
        else
          ++out.wrong_type;
      } else if (topic == topics.goal) {
        if (const auto g = m.instantiate<geometry_msgs::PoseStamped>())
          keep(out.goals, pose_of(stamp_of(g->header.stamp, m), g->pose));
        else
          ++out.wrong_type;
      } else if (topic == topics.scan) {
        if (const auto s = m.instantiate<sensor_msgs::LaserScan>())
          out.scans.push_back({stamp_of(s->header.stamp, m), s->angle_min, s->angle_increment,
                               s->range_max, s->ranges});
        else
          ++out.wrong_type;
      }
    }
  } catch (const rosbag::BagException& e) {
    throw BagError(name + ": not a readable ROS 1 bag (" + e.what() + ")");
  } catch (const ros::Exception& e) {
    throw BagError(name + ": " + e.what());
  }
  if (out.poses.empty())
    throw BagError(name + ": no poses on " + topics.pose +
                   " (geometry_msgs/PoseWithCovarianceStamped; --pose names another topic)");
  return out;
}

}  // namespace pss::bridge
