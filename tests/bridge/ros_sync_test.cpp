// The ROS bridge's samples without ROS: yaw from quaternions, the pose carried forward by the
// odometry, and the topics it has not heard from.
#include "pss/bridge/ros_sync.hpp"

#include <cmath>

#include "gtest/gtest.h"

namespace pss::bridge {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(RosSync, YawFromQuaternions) {
  // a rotation by a about z is (0, 0, sin(a/2), cos(a/2))
  for (double a : {0.0, 0.5, -1.2, 3.0, -3.0}) {
    EXPECT_NEAR(yaw_from_quaternion(0, 0, std::sin(a / 2), std::cos(a / 2)), a, 1e-12) << a;
  }
  // a half turn either way is pi in magnitude
  EXPECT_NEAR(std::abs(yaw_from_quaternion(0, 0, 1, 0)), kPi, 1e-12);
  // a tilt about x does not change the heading: Rz(yaw) * Rx(roll)
  const double roll = 0.1, yaw = 0.7;
  const double cr = std::cos(roll / 2), sr = std::sin(roll / 2), cy = std::cos(yaw / 2),
               sy = std::sin(yaw / 2);
  EXPECT_NEAR(yaw_from_quaternion(sr * cy, sr * sy, cr * sy, cr * cy), yaw, 1e-12);
}

TEST(RosSync, NothingBeforeThePoseThenThePoseAsItIs) {
  RosSyncState s;
  EXPECT_FALSE(s.sample());
  s.goal(5.0, 6.0);
  EXPECT_FALSE(s.sample());
  s.pose(100.0, 1.0, 2.0, 0.5);
  const auto a = s.sample();
  ASSERT_TRUE(a);
  EXPECT_EQ(a->stamp, 100.0);
  EXPECT_EQ(a->x, 1.0);
  EXPECT_EQ(a->theta, 0.5);
  EXPECT_EQ(a->v, 0.0);
  EXPECT_FALSE(a->has_odometry);
  EXPECT_FALSE(a->carried);
  ASSERT_TRUE(a->goal);
  EXPECT_EQ(a->goal->first, 5.0);
}

TEST(RosSync, ThePoseIsCarriedForwardByTheOdometry) {
  RosSyncState s;
  // odometry in its own frame: the robot drives along the odometry's y axis at 0.5 m/s
  for (int k = 0; k <= 20; ++k) {
    const double t = 100.0 + 0.1 * k;
    s.odometry(t, 10.0, 20.0 + 0.05 * k, kPi / 2, 0.5, 0.0);
  }
  // localised at t = 100.5 in the map, heading along the map's x axis
  s.pose(100.5, 1.0, 2.0, 0.0);
  const auto a = s.sample();
  ASSERT_TRUE(a);
  EXPECT_TRUE(a->carried);
  EXPECT_EQ(a->stamp, 102.0);
  EXPECT_EQ(a->pose_stamp, 100.5);
  // 1.5 s at 0.5 m/s straight ahead: 0.75 m along the map's x (doubles' rounding only)
  EXPECT_NEAR(a->x, 1.75, 1e-12);
  EXPECT_NEAR(a->y, 2.0, 1e-12);
  EXPECT_NEAR(a->theta, 0.0, 1e-12);
  EXPECT_EQ(a->v, 0.5);
  // a turn in the odometry turns the carried pose as much
  s.odometry(102.1, 10.0, 20.05 * 1.0 + 1.0, kPi / 2 + 0.3, 0.5, 3.0);
  EXPECT_NEAR(s.sample()->theta, 0.3, 1e-12);
  EXPECT_EQ(s.sample()->omega, 3.0);
  // odometry older than the pose's stamp is not extrapolated: the pose as it is
  RosSyncState t;
  t.odometry(99.0, 0, 0, 0, 0.2, 0);
  t.pose(100.0, 1.0, 2.0, 0.0);
  EXPECT_FALSE(t.sample()->carried);
  EXPECT_EQ(t.sample()->stamp, 100.0);
  EXPECT_EQ(t.sample()->v, 0.2);
}

TEST(RosSync, AnOdometryClockThatJumpsBackStartsOver) {
  RosSyncState s;
  s.odometry(100.0, 0, 0, 0, 0, 0);
  s.odometry(101.0, 1, 0, 0, 0, 0);
  s.odometry(50.0, 5, 0, 0, 0, 0);  // a bag played again
  s.pose(100.5, 0, 0, 0);
  EXPECT_FALSE(s.sample()->carried);  // nothing of the old clock is used
}

TEST(RosSync, TopicsNotHeardFromAreSaidOnce) {
  TopicWatch w(0.0, 5.0);
  const auto pose = w.add("/amcl_pose", "geometry_msgs/PoseWithCovarianceStamped");
  const auto odom = w.add("/odom", "nav_msgs/Odometry");
  const auto goal = w.add("/move_base/current_goal", "geometry_msgs/PoseStamped", false);
  w.heard(pose, 1.0);
  EXPECT_TRUE(w.check(4.0).empty());
  // 5 s after the start and after the pose: odometry never came, the goal neither (said as no
  // goal yet), the pose stopped
  auto lines = w.check(6.5);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_NE(lines[0].find("nothing on /amcl_pose"), std::string::npos) << lines[0];
  EXPECT_NE(lines[1].find("no message on /odom"), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find("no goal yet"), std::string::npos) << lines[2];
  EXPECT_TRUE(w.check(6.8).empty());  // once
  // the pose comes back, odometry comes for the first time: "again" only for the pose, which
  // had sent before its silence; a goal, once heard, is never silent
  w.heard(pose, 7.0);
  w.heard(odom, 7.0);
  w.heard(goal, 7.0);
  lines = w.check(7.5);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0], "messages on /amcl_pose again");
  EXPECT_EQ(lines[1], "first message on /odom after 7 s");
  w.heard(pose, 100.0);
  w.heard(odom, 100.0);
  EXPECT_TRUE(w.check(101.0).empty());
  EXPECT_EQ(w.topics()[odom].messages, 2u);
  // silent again after its first messages, then back: now it is "again"
  EXPECT_EQ(w.check(106.0).size(), 2u);
  w.heard(odom, 107.0);
  lines = w.check(107.5);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], "messages on /odom again");
}

TEST(RosSync, APoseThatComesLateIsSaidAsTheFirstNotAsAgain) {
  // AMCL publishes only once the robot has moved: the bridge says it has heard nothing, then
  // the first pose comes (the line was "messages on /amcl_pose again")
  TopicWatch w(0.0, 5.0);
  const auto pose = w.add("/amcl_pose", "geometry_msgs/PoseWithCovarianceStamped");
  ASSERT_EQ(w.check(6.0).size(), 1u);
  w.heard(pose, 12.0);
  EXPECT_EQ(w.check(12.5), std::vector<std::string>{"first message on /amcl_pose after 12 s"});
}

}  // namespace
}  // namespace pss::bridge
