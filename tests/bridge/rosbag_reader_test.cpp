// ROS 1 bags: a bag written here (rosbag storage) of a robot driving in a 6 m x 4 m room —
// localisation at 2 Hz, odometry at 20 Hz in a frame of its own with 2% scale drift, two
// navigation goals and a laser at 5 Hz, compressed — read back as recorded, and imported by `pss
// import rosbag` into a truth through every pose, syncs with the goals given, a map with the room's
// walls, which `pss evaluate` scores. C++17, like ROS 1's headers.
#include "pss/bridge/rosbag_reader.hpp"

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <sensor_msgs/LaserScan.h>

#include <cmath>

#include "bridge/processes.hpp"
#include "gtest/gtest.h"

namespace pss {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;
constexpr double kStart = 1000.0;  // the bag's first stamp, s

struct Pose {
  double x, y, theta;
};

// the robot's true path: 0.2 m/s east from (1, 1) for 20 s, standing 4 s, turning left on the
// spot for 2 s, 0.2 m/s north for 10 s to (5, 3)
Pose truth_at(double t) {
  const double s = t - kStart;
  if (s <= 20.0) return {1.0 + 0.2 * s, 1.0, 0.0};
  if (s <= 24.0) return {5.0, 1.0, 0.0};
  if (s <= 26.0) return {5.0, 1.0, (kPi / 2) * (s - 24.0) / 2.0};
  return {5.0, 1.0 + 0.2 * std::min(10.0, s - 26.0), kPi / 2};
}
constexpr double kEnd = kStart + 36.0;

geometry_msgs::Quaternion heading(double theta) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(theta / 2);
  q.w = std::cos(theta / 2);
  return q;
}

// the distance from (x, y) inside the room [0, 6] x [0, 4] to its wall along `a`
float to_wall(double x, double y, double a) {
  const double dx = std::cos(a), dy = std::sin(a);
  double r = 1e9;
  if (dx > 1e-12) r = std::min(r, (6.0 - x) / dx);
  if (dx < -1e-12) r = std::min(r, -x / dx);
  if (dy > 1e-12) r = std::min(r, (4.0 - y) / dy);
  if (dy < -1e-12) r = std::min(r, -y / dy);
  return static_cast<float>(r);
}

fs::path write_bag(const std::string& name) {
  const fs::path path = test::output_dir() / name;
  rosbag::Bag bag(path.string(), rosbag::bagmode::Write);
  bag.setCompression(rosbag::compression::BZ2);  // as `rosbag record --bz2` writes them
  // odometry: its own frame (origin at the start, rotated by 0.3 rad) and 2% long
  const Pose o0 = truth_at(kStart);
  const double rot = 0.3, scale = 1.02;
  for (int k = 0; kStart + 0.05 * k <= kEnd + 1e-9; ++k) {
    const double t = kStart + 0.05 * k;
    const Pose p = truth_at(t);
    const double dx = scale * (p.x - o0.x), dy = scale * (p.y - o0.y);
    nav_msgs::Odometry m;
    m.header.stamp = ros::Time(t);
    m.header.frame_id = "odom";
    m.pose.pose.position.x = std::cos(rot) * dx - std::sin(rot) * dy;
    m.pose.pose.position.y = std::sin(rot) * dx + std::cos(rot) * dy;
    m.pose.pose.orientation = heading(p.theta + rot);
    bag.write("/odom", ros::Time(t), m);
  }
  // localisation at 2 Hz (AMCL's rate while driving)
  for (int k = 0; kStart + 0.5 * k <= kEnd + 1e-9; ++k) {
    const double t = kStart + 0.5 * k;
    const Pose p = truth_at(t);
    geometry_msgs::PoseWithCovarianceStamped m;
    m.header.stamp = ros::Time(t);
    m.header.frame_id = "map";
    m.pose.pose.position.x = p.x;
    m.pose.pose.position.y = p.y;
    m.pose.pose.orientation = heading(p.theta);
    bag.write("/amcl_pose", ros::Time(t), m);
  }
  // the goals: the corner, then the end
  for (const auto& [t, x, y] :
       {std::tuple{kStart, 5.0, 1.0}, std::tuple{kStart + 24.0, 5.0, 3.0}}) {
    geometry_msgs::PoseStamped m;
    m.header.stamp = ros::Time(t);
    m.header.frame_id = "map";
    m.pose.position.x = x;
    m.pose.position.y = y;
    m.pose.orientation = heading(0.0);
    bag.write("/move_base/current_goal", ros::Time(t), m);
  }
  // the laser at 5 Hz: 360 beams all round, 10 m
  for (int k = 0; kStart + 0.2 * k <= kEnd + 1e-9; ++k) {
    const double t = kStart + 0.2 * k;
    const Pose p = truth_at(t);
    sensor_msgs::LaserScan m;
    m.header.stamp = ros::Time(t);
    m.header.frame_id = "laser";
    m.angle_min = static_cast<float>(-kPi);
    m.angle_increment = static_cast<float>(2 * kPi / 360);
    m.angle_max = static_cast<float>(kPi - 2 * kPi / 360);
    m.range_min = 0.05f;
    m.range_max = 10.0f;
    for (int i = 0; i < 360; ++i)
      m.ranges.push_back(to_wall(p.x, p.y, p.theta + m.angle_min + i * m.angle_increment));
    bag.write("/scan", ros::Time(t), m);
  }
  bag.close();
  return path;
}

TEST(RosbagReader, ReadsTheTopicsAsRecorded) {
  const fs::path path = write_bag("read.bag");
  const bridge::BagContents c = bridge::read_rosbag(path, {});
  EXPECT_EQ(c.poses.size(), 73u);  // 36 s at 2 Hz, both ends
  EXPECT_EQ(c.odometry.size(), 721u);
  EXPECT_EQ(c.goals.size(), 2u);
  EXPECT_EQ(c.scans.size(), 181u);
  EXPECT_EQ(c.messages, 73u + 721u + 2u + 181u);
  EXPECT_EQ(c.wrong_type, 0u);
  EXPECT_DOUBLE_EQ(c.poses[10].t, kStart + 5.0);
  // ros::Time keeps nanoseconds: the stamps come back within one
  EXPECT_NEAR(c.poses[10].x, 2.0, 1e-12);
  EXPECT_NEAR(c.poses.back().theta, kPi / 2, 1e-12);
  EXPECT_EQ(c.scans[0].ranges.size(), 360u);
  EXPECT_DOUBLE_EQ(c.goals[1].y, 3.0);

  // another topic for the poses: the odometry's pose type is not a localisation pose
  bridge::BagTopics odd;
  odd.pose = "/odom";
  EXPECT_THROW(bridge::read_rosbag(path, odd), bridge::BagError);
  EXPECT_THROW(bridge::read_rosbag(test::output_dir() / "nosuch.bag", {}), bridge::BagError);
  const std::string junk = test::write_file("junk.bag", "#ROSBAG V2.0\nnot really");
  EXPECT_THROW(bridge::read_rosbag(junk, {}), bridge::BagError);
}

TEST(RosbagImport, ABagBecomesTheFilesOfACarmenImportAndIsEvaluated) {
  const fs::path bag = write_bag("robot.bag");
  const fs::path out = test::output_dir() / "rosbag_import";
  fs::remove_all(out);
  const test::Run r = test::run_pss("import rosbag " + bag.string() + " --out " + out.string() +
                                    " --runs 2 --period 3");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(out / "import.json");
  const json import = json::parse(in);
  EXPECT_EQ(import["format"], "rosbag");
  EXPECT_EQ(import["robot"], "robot");
  EXPECT_EQ(import["poses"], 73);
  EXPECT_EQ(import["goals"], 2);
  EXPECT_EQ(import["corrected_poses"]["kept"], 73);
  EXPECT_EQ(import["map"]["source"], "scans");

  // the truth passes through every localisation pose (the 10 Hz samples fall on them)
  const auto truth = test::read_jsonl(out / "truth.jsonl");
  ASSERT_EQ(truth.size(), 361u);
  for (int k = 0; k <= 72; ++k) {
    const json& s = truth[static_cast<std::size_t>(5 * k)];
    const Pose p = truth_at(kStart + 0.5 * k);
    // the samples' times are begin + i / 10 and the knots' stamps are nanosecond-rounded
    EXPECT_NEAR(s["t"].get<double>(), kStart + 0.5 * k, 1e-6);
    EXPECT_NEAR(s["x"].get<double>(), p.x, 1e-6) << k;
    EXPECT_NEAR(s["y"].get<double>(), p.y, 1e-6) << k;
  }
  // between the poses the odometry shapes it, its drift removed: on the line y = 1 while
  // driving east (a straight line here either way; 1 mm for the nanosecond stamps)
  for (int i = 1; i < 200; i += 2)
    EXPECT_NEAR(truth[static_cast<std::size_t>(i)]["y"].get<double>(), 1.0, 1e-3);

  // the syncs carry the goal given last at their stamp
  for (int k = 0; k < 2; ++k) {
    const auto syncs = test::read_jsonl(out / "runs" / std::to_string(k) / "syncs.jsonl");
    ASSERT_GT(syncs.size(), 5u);
    for (const auto& m : syncs) {
      const double gy = m["stamp"].get<double>() < kStart + 24.0 ? 1.0 : 3.0;
      EXPECT_EQ(m["goal"]["y"].get<double>(), gy) << m.dump();
    }
  }

  // the map has the room's walls: a wall cell occupied, the room's middle free
  std::ifstream yaml(out / "map.yaml");
  std::stringstream ys;
  ys << yaml.rdbuf();
  EXPECT_NE(ys.str().find("resolution: 0.05"), std::string::npos) << ys.str();
  EXPECT_GT(import["map"]["occupied_cells"].get<int>(), 300);  // 20 m of wall at 5 cm

  // and pss evaluate scores it
  const test::Run e =
      test::run_pss("evaluate --world " + (out / "map.yaml").string() + " --runs " + out.string() +
                    " --predictors pss,extrapolation --rate 2 --no-plots");
  ASSERT_EQ(e.code, 0) << e.err;
  std::ifstream rin(out / "results.json");
  const json results = json::parse(rin);
  EXPECT_EQ(results["runs"], 2);
  EXPECT_EQ(results["import"]["format"], "rosbag");
  EXPECT_TRUE(fs::exists(out / "runs" / "0" / "pss.jsonl"));
}

TEST(RosbagReader, TheSampleBagIsTheRoomOfTheseTests) {
  // samples/ros/room.bag is a bag write_bag() wrote
  const bridge::BagContents c =
      bridge::read_rosbag(fs::path(PSS_SAMPLES_DIR) / "ros" / "room.bag", {});
  EXPECT_EQ(c.poses.size(), 73u);
  EXPECT_EQ(c.goals.size(), 2u);
  EXPECT_EQ(c.scans.size(), 181u);
  EXPECT_NEAR(c.poses.back().y, truth_at(kEnd).y, 1e-12);
}

TEST(RosbagImport, BadBagsAndOptionsSayWhatIsWrong) {
  const fs::path bag = write_bag("bad_options.bag");
  const fs::path out = test::output_dir() / "rosbag_bad";
  for (const std::string& args :
       {"import rosbag --out " + out.string(),
        "import rosbag /nonexistent.bag --out " + out.string(),
        "import rosbag " + bag.string() + " --out " + out.string() + " --pose /nothing",
        "import rosbag " + bag.string() + " --out " + out.string() + " --scan /none",
        "import rosbag " + bag.string() + " --out " + out.string() + " --map /no/map.yaml",
        "import rosbag " + bag.string(),
        "import rosbag " + bag.string() + " --out " + out.string() + " --period 0"}) {
    const test::Run r = test::run_pss(args);
    EXPECT_EQ(r.code, 1) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
}

}  // namespace
}  // namespace pss
