// Reading CARMEN logs: the messages the importer uses, the odometry rebased on corrected poses,
// evenly spread odometry stamps, gzip, and every bad input as one message naming file and line.
#include "pss/predictor/carmen_log.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "test_util.hpp"

namespace pss {
namespace {

// a FLASER line with n beams of `range` at the corrected pose (x, y, theta), stamped t
std::string flaser(double x, double y, double theta, double t, int n = 3, double range = 2.0) {
  std::string line = "FLASER " + std::to_string(n);
  for (int i = 0; i < n; ++i) line += " " + std::to_string(range);
  const std::string pose =
      " " + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(theta);
  return line + pose + pose + " " + std::to_string(t) + " host " + std::to_string(t) + "\n";
}

std::string odom(double x, double y, double theta, double t) {
  return "ODOM " + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(theta) +
         " 0 0 0 " + std::to_string(t) + " host " + std::to_string(t) + "\n";
}

std::string expect_error(const std::string& text) {
  try {
    parse_carmen_log(text, "log");
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return "";
}

TEST(CarmenLog, ReadsLasersOdometryAndParameters) {
  const std::string text = "# a comment\nPARAM robot_frontlaser_offset 0.1 host 0\n" +
                           odom(0, 0, 0, 0.5) + flaser(1.0, 2.0, 0.5, 1.0) + "NEFF 12\n" +
                           odom(1.0, 2.0, 0.5, 0.0) + odom(1.2, 2.1, 0.5, 1.5) +
                           flaser(1.5, 2.2, 0.6, 2.0);
  const CarmenLog log = parse_carmen_log(text, "log");
  EXPECT_EQ(log.lines, 8u);
  EXPECT_EQ(log.skipped, 3u);  // the comment, PARAM and NEFF
  ASSERT_EQ(log.scans.size(), 2u);
  const CarmenScan& s = log.scans[0];
  EXPECT_DOUBLE_EQ(s.t, 1.0);
  EXPECT_DOUBLE_EQ(s.pose.x, 1.0);
  EXPECT_DOUBLE_EQ(s.pose.theta, 0.5);
  EXPECT_EQ(s.line, 4u);
  ASSERT_EQ(s.ranges.size(), 3u);
  EXPECT_FLOAT_EQ(s.ranges[1], 2.0f);
  // beams over 180 degrees from -90; the laser 0.1 m ahead of the robot
  EXPECT_DOUBLE_EQ(s.start_angle, -0.5 * std::numbers::pi);
  EXPECT_DOUBLE_EQ(s.angle_step, 0.5 * std::numbers::pi);
  EXPECT_NEAR(s.laser.x, 1.0 + 0.1 * std::cos(0.5), 1e-12);
  EXPECT_NEAR(s.laser.y, 2.0 + 0.1 * std::sin(0.5), 1e-12);
  // the ODOM line at the laser's pose right after it rebases the odometry, at the laser's time
  ASSERT_EQ(log.odometry.size(), 3u);
  EXPECT_FALSE(log.odometry[0].reset);
  EXPECT_TRUE(log.odometry[1].reset);
  EXPECT_DOUBLE_EQ(log.odometry[1].t, 1.0);
  EXPECT_FALSE(log.odometry[2].reset);
  EXPECT_DOUBLE_EQ(log.odometry[2].t, 1.5);
}

TEST(CarmenLog, ReadsRobotLaser1AndRearLasers) {
  // ROBOTLASER1: 2 beams over 90 degrees from -45, max range 8, no remissions, laser and robot
  // poses
  const std::string robotlaser =
      "ROBOTLASER1 0 -0.785398 1.570796 0.785398 8.0 0.01 0 2 1.5 2.5 0 "
      "3.1 4.1 0.2 3.0 4.0 0.2 0.3 0.0 0.5 0.5 0.0 12.5 host 12.5\n";
  const CarmenLog log = parse_carmen_log(robotlaser + "PARAM robot_rearlaser_offset 0.2\n" +
                                             "RLASER 1 3.0 5 6 0.0 5 6 0.0 13.0 host 13.0\n",
                                         "log");
  ASSERT_EQ(log.scans.size(), 2u);
  EXPECT_DOUBLE_EQ(log.scans[0].t, 12.5);
  EXPECT_DOUBLE_EQ(log.scans[0].pose.x, 3.0);
  EXPECT_DOUBLE_EQ(log.scans[0].laser.x, 3.1);
  EXPECT_DOUBLE_EQ(log.scans[0].max_range, 8.0);
  EXPECT_NEAR(log.scans[0].angle_step, 1.570796, 1e-12);
  // the rear laser faces backwards, 0.2 m from the centre
  EXPECT_NEAR(log.scans[1].laser.theta, -std::numbers::pi, 1e-12);
  EXPECT_NEAR(log.scans[1].laser.x, 5.2, 1e-12);
}

TEST(CarmenLog, BadLinesNameTheLineAndTheField) {
  EXPECT_EQ(expect_error(flaser(0, 0, 0, 1) + "FLASER 180 1 2 3\n"),
            "log:2: FLASER needs 191 fields (n r1 .. rn x y theta odom_x odom_y odom_theta "
            "timestamp host logger_timestamp), the line has 5");
  EXPECT_EQ(expect_error(flaser(0, 0, 0, 1) + "ODOM 1 2 nan 0 0 0 5 host 5\n"),
            "log:2: ODOM theta: expected a finite number, got 'nan'");
  EXPECT_EQ(expect_error("ODOM 1 2 3 0 0 0 inf host 5\n" + flaser(0, 0, 0, 1)),
            "log:1: ODOM timestamp: expected a finite number, got 'inf'");
  EXPECT_EQ(expect_error("FLASER 2 1.0 x2 0 0 0 0 0 0 1 host 1\n"),
            "log:1: FLASER range: expected a finite number, got 'x2'");
  EXPECT_EQ(expect_error("FLASER -3 0 0 0 0 0 0 1 host 1\n"),
            "log:1: FLASER beam count: expected a count, got '-3'");
  EXPECT_EQ(expect_error("ODOM 0 0 0 0 0 0\n"),
            "log:1: ODOM needs 10 fields (x y theta tv rv accel timestamp host logger_timestamp), "
            "the line has 7");
  EXPECT_EQ(expect_error(odom(0, 0, 0, 1) + "NEFF 3\n"),
            "log: no corrected poses (no FLASER, RLASER or ROBOTLASER1 line)");
  EXPECT_EQ(expect_error(""), "log: no corrected poses (no FLASER, RLASER or ROBOTLASER1 line)");
}

TEST(CarmenLog, SpreadsBurstyOdometryEvenlyBetweenLasers) {
  // four lines stamped in a burst between lasers at 10 and 12 s, the last one at 12 s
  std::string text = flaser(0, 0, 0, 10.0) + odom(0, 0, 0, 0.0) + odom(0.1, 0, 0, 11.9) +
                     odom(0.2, 0, 0, 11.9) + odom(0.3, 0, 0, 11.95) + odom(0.4, 0, 0, 12.0) +
                     flaser(0.4, 0, 0, 12.0);
  CarmenLog log = parse_carmen_log(text, "log");
  EXPECT_EQ(spread_odometry_stamps(log), 3u);  // 11.9, 11.9 and 11.95 moved by over 50 ms
  ASSERT_EQ(log.odometry.size(), 5u);
  EXPECT_DOUBLE_EQ(log.odometry[0].t, 10.0);  // the rebasing line stays at the laser's stamp
  EXPECT_DOUBLE_EQ(log.odometry[1].t, 10.5);
  EXPECT_DOUBLE_EQ(log.odometry[2].t, 11.0);
  EXPECT_DOUBLE_EQ(log.odometry[3].t, 11.5);
  EXPECT_DOUBLE_EQ(log.odometry[4].t, 12.0);
  // raw odometry that does not end on the laser's stamp: spread inside the interval
  text =
      flaser(0, 0, 0, 10.0) + odom(5, 5, 0, 10.9) + odom(5.1, 5, 0, 10.95) + flaser(1, 0, 0, 13.0);
  log = parse_carmen_log(text, "log");
  spread_odometry_stamps(log);
  EXPECT_DOUBLE_EQ(log.odometry[0].t, 11.0);
  EXPECT_DOUBLE_EQ(log.odometry[1].t, 12.0);
}

class CarmenFile : public ::testing::Test {
 protected:
  std::filesystem::path write(const std::string& name, const std::string& bytes) {
    const auto p = test::output_dir() / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  static std::string gzip(const std::string& text) {
    z_stream z{};
    deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
    std::string out(compressBound(static_cast<uLong>(text.size())) + 64, '\0');
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
    z.avail_in = static_cast<uInt>(text.size());
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = static_cast<uInt>(out.size());
    deflate(&z, Z_FINISH);
    out.resize(z.total_out);
    deflateEnd(&z);
    return out;
  }
  std::string text_ =
      flaser(0, 0, 0, 1.0) + odom(0, 0, 0, 0.0) + odom(0.5, 0, 0, 2.0) + flaser(0.5, 0, 0, 2.0);
};

TEST_F(CarmenFile, ReadsPlainAndGzippedLogsAlike) {
  const CarmenLog plain = read_carmen_log(write("plain.log", text_));
  const CarmenLog zipped = read_carmen_log(write("zipped.log.gz", gzip(text_)));
  EXPECT_EQ(plain.scans.size(), 2u);
  EXPECT_EQ(zipped.scans.size(), 2u);
  EXPECT_EQ(zipped.odometry.size(), plain.odometry.size());
  // concatenated members, as cat a.gz b.gz writes them
  const CarmenLog twice = read_carmen_log(write("twice.log.gz", gzip(text_) + gzip(text_)));
  EXPECT_EQ(twice.scans.size(), 4u);
}

TEST_F(CarmenFile, TruncatedCorruptAndMissingFilesAreErrors) {
  const std::string z = gzip(text_);
  auto message = [](const std::filesystem::path& p) {
    try {
      read_carmen_log(p);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const auto cut = write("cut.log.gz", z.substr(0, z.size() / 2));
  EXPECT_EQ(message(cut).rfind(cut.string() + ": truncated gzip data", 0), 0u) << message(cut);
  std::string bad = z;
  bad[bad.size() / 2] ^= 0x55;
  bad[bad.size() / 2 + 1] ^= 0x55;
  const auto corrupt = write("corrupt.log.gz", bad);
  EXPECT_EQ(message(corrupt).rfind(corrupt.string() + ": corrupt gzip data", 0), 0u)
      << message(corrupt);
  // a plain log cut in the middle of a line: the line has too few fields
  const auto cut_plain = write("cut.log", text_.substr(0, text_.size() - 30));
  EXPECT_NE(message(cut_plain).find(cut_plain.string() + ":4: FLASER needs"), std::string::npos)
      << message(cut_plain);
  EXPECT_EQ(message(test::output_dir() / "absent.log"),
            (test::output_dir() / "absent.log").string() + ": cannot open file");
}

TEST(CarmenData, ReadsEveryLogOfTheSharedData) {
  const auto dir = test::shared_dir() / "data" / "carmen";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << dir << " is absent";
  for (const char* name : {"aces", "edmonton"}) {
    const CarmenLog log = read_carmen_log(dir / (std::string(name) + "-corrected.log.gz"));
    // the README's counts
    EXPECT_EQ(log.scans.size(), std::string(name) == "aces" ? 440u : 340u) << name;
    EXPECT_EQ(log.odometry.size(), std::string(name) == "aces" ? 7814u : 6351u) << name;
    // every scan is followed by its rebasing line
    std::size_t resets = 0;
    for (const auto& o : log.odometry) resets += o.reset;
    EXPECT_EQ(resets, log.scans.size()) << name;
  }
}

}  // namespace
}  // namespace pss
