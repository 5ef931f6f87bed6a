#include "pss/predictor/sensors.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "pss/predictor/world.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

// distance from p along direction a to the inside of the room [0, sx] x [0, sy]
double room_distance(double px, double py, double a, double sx, double sy) {
  const double dx = std::cos(a), dy = std::sin(a);
  double t = std::numeric_limits<double>::infinity();
  if (dx > 1e-12) t = std::min(t, (sx - px) / dx);
  if (dx < -1e-12) t = std::min(t, -px / dx);
  if (dy > 1e-12) t = std::min(t, (sy - py) / dy);
  if (dy < -1e-12) t = std::min(t, -py / dy);
  return t;
}

// where a sensor mounted at `m` sits in the world when the robot is at `pose`
std::pair<double, double> mount_position(const Pose2& pose, const SensorMount& m) {
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  return {pose.x + c * m.x - s * m.y, pose.y + s * m.x + c * m.y};
}

TEST(SensorSimulator, IdealLaserRangesAreExactRayDistances) {
  const auto world = test::box_room(6.0f, 4.0f);
  SensorSimulator sim(*world);
  const Pose2 pose{2.3, 1.6, 0.7};
  const SensorReadings r = sim.scan(pose, nullptr);
  ASSERT_EQ(r.lasers.size(), 2u);
  for (std::size_t l = 0; l < r.lasers.size(); ++l) {
    const LaserSpec& spec = world->robot().lasers[l];
    const auto [ox, oy] = mount_position(pose, spec.mount);
    ASSERT_EQ(r.lasers[l].ranges.size(), 361u);
    for (int i = 0; i < 361; ++i) {
      const double a = pose.theta + spec.mount.theta + spec.beam_angle(i);
      // Embree works in float: about 1e-6 relative over a few metres
      EXPECT_NEAR(r.lasers[l].ranges[i], room_distance(ox, oy, a, 6.0, 4.0), 1e-4)
          << l << " beam " << i;
      EXPECT_NEAR(r.lasers[l].angles[i], spec.beam_angle(i), 1e-6);  // stored as float
    }
  }
}

TEST(SensorSimulator, IdealSonarReportsTheNearestRayOfItsCone) {
  const auto world = test::box_room(6.0f, 4.0f);
  SensorSimulator sim(*world);
  const Pose2 pose{1.0, 1.0, 0.3};
  const SensorReadings r = sim.scan(pose, nullptr);
  ASSERT_EQ(r.sonars.size(), 24u);
  for (std::size_t i = 0; i < r.sonars.size(); ++i) {
    const SonarSpec& spec = world->robot().sonars[i];
    const auto [ox, oy] = mount_position(pose, spec.mount);
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k < spec.cone_rays; ++k) {
      const double f = double(k) / (spec.cone_rays - 1) - 0.5;
      best = std::min(
          best, room_distance(ox, oy, pose.theta + spec.mount.theta + f * spec.cone, 6.0, 4.0));
    }
    if (best > spec.max_range) {
      EXPECT_TRUE(std::isinf(r.sonars[i].range)) << i;
    } else {
      EXPECT_NEAR(r.sonars[i].range, best, 1e-4) << i;  // float ray casting
    }
  }
}

TEST(SensorSimulator, NothingInRangeIsNoEcho) {
  const auto world = test::box_room(40.0f, 4.0f);
  SensorSimulator sim(*world);
  const SensorReadings r = sim.scan({1.0, 2.0, 0.0}, nullptr);
  // the cone's edge rays (7.5 degrees) reach the side walls only after 15 m; sonar reach 8 m
  EXPECT_TRUE(std::isinf(r.sonars[0].range));
  EXPECT_TRUE(std::isinf(r.lasers[0].ranges[180]));  // 38.8 m ahead, laser reach 30 m
  EXPECT_NEAR(r.lasers[0].ranges[0], 2.0f, 1e-4f);   // the side wall; float ray casting
}

TEST(SensorSimulator, ARangeLimitDropsTheEchoesBeyondItAndNoOther) {
  // a room 12 m long: echoes from 0.1 m to over 9 m
  const auto world = test::box_room(12.0f, 4.0f);
  SensorSimulator full(*world), limited(*world);
  limited.set_range_limit(3.0);
  const Pose2 pose{2.3, 1.6, 0.4};
  const SensorReadings a = full.scan(pose, nullptr), b = limited.scan(pose, nullptr);
  std::size_t near = 0, far = 0;
  for (std::size_t l = 0; l < a.lasers.size(); ++l) {
    for (std::size_t i = 0; i < a.lasers[l].ranges.size(); ++i) {
      const float r = a.lasers[l].ranges[i];
      if (r <= 3.0f) {
        EXPECT_EQ(b.lasers[l].ranges[i], r);  // the same ray, the same hit
        ++near;
      } else {
        EXPECT_TRUE(std::isinf(b.lasers[l].ranges[i])) << r;
        ++far;
      }
    }
  }
  EXPECT_GT(near, 100u);
  EXPECT_GT(far, 100u);
  for (std::size_t i = 0; i < a.sonars.size(); ++i) {
    if (a.sonars[i].range <= 3.0f) {
      EXPECT_EQ(b.sonars[i].range, a.sonars[i].range);
    } else {
      EXPECT_TRUE(std::isinf(b.sonars[i].range));
    }
  }
}

TEST(SensorSimulator, LaserNoiseIsGaussianWithTheConfiguredSigma) {
  const auto world = test::box_room(6.0f, 4.0f);
  SensorSimulator sim(*world);
  const Pose2 pose{3.0, 2.0, 0.0};
  const float exact = sim.scan(pose, nullptr).lasers[0].ranges[180];
  double sum = 0.0, sum2 = 0.0;
  const int n = 4000;
  for (int seed = 0; seed < n; ++seed) {
    Rng rng(seed);
    const double e = sim.scan(pose, &rng).lasers[0].ranges[180] - exact;
    sum += e;
    sum2 += e * e;
  }
  const double sigma = world->robot().lasers[0].range_sigma;
  // mean within 4 standard errors; the sample sigma within 5% (4000 samples: its s.e. is ~1.1%)
  EXPECT_NEAR(sum / n, 0.0, 4.0 * sigma / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum2 / n), sigma, 0.05 * sigma);
}

TEST(SensorSimulator, SameSeedSameScan) {
  const auto world = test::box_room(6.0f, 4.0f);
  SensorSimulator sim(*world);
  Rng a(42), b(42);
  const SensorReadings ra = sim.scan({2.0, 2.0, 1.0}, &a);
  const SensorReadings rb = sim.scan({2.0, 2.0, 1.0}, &b);
  EXPECT_EQ(ra.lasers[0].ranges, rb.lasers[0].ranges);
  for (std::size_t i = 0; i < ra.sonars.size(); ++i)
    EXPECT_EQ(ra.sonars[i].range, rb.sonars[i].range);
}

// The sonar facing the south wall at incidence `alpha_deg`: the share of scans without echo.
struct IncidenceStats {
  double no_echo = 0.0;
  double expected_no_echo = 0.0;
  double mean_range = 0.0;
  double ideal_range = 0.0;
};

IncidenceStats incidence(double alpha_deg, int scans) {
  const auto world = test::box_room(12.0f, 12.0f);
  SensorSimulator sim(*world);
  // sonar 18 points to -90 degrees in the robot frame; turning the robot tilts it off the normal
  const Pose2 pose{6.0, 1.2, deg_to_rad(alpha_deg)};
  const std::size_t sonar = 18;
  IncidenceStats s;
  s.ideal_range = sim.scan(pose, nullptr).sonars[sonar].range;
  s.expected_no_echo =
      world->materials()[0].sonar.probability(deg_to_rad(alpha_deg), s.ideal_range);
  int echoes = 0;
  for (int seed = 0; seed < scans; ++seed) {
    Rng rng(1000 + seed);
    const float r = sim.scan(pose, &rng).sonars[sonar].range;
    if (std::isinf(r)) continue;
    ++echoes;
    s.mean_range += r;
  }
  s.no_echo = 1.0 - double(echoes) / scans;
  s.mean_range = echoes > 0 ? s.mean_range / echoes : 0.0;
  return s;
}

TEST(SensorSimulator, SonarAtNormalIncidenceAlwaysEchoes) {
  const IncidenceStats s = incidence(0.0, 2000);
  EXPECT_EQ(s.expected_no_echo, 0.0);
  EXPECT_EQ(s.no_echo, 0.0);
  // range noise sigma 0.02 m over 2000 echoes: the mean is within 2 mm of the truth
  EXPECT_NEAR(s.mean_range, s.ideal_range, 0.002);
}

TEST(SensorSimulator, SonarAtGrazingIncidenceReflectsAsThePaperModelSays) {
  for (double alpha : {35.0, 42.0, 48.0}) {
    const int n = 3000;
    const IncidenceStats s = incidence(alpha, n);
    ASSERT_GT(s.expected_no_echo, 0.05) << alpha;
    ASSERT_LT(s.expected_no_echo, 0.95) << alpha;
    // binomial share: within 4 standard errors of P(r | alpha, d) at the nearest hit
    const double se = std::sqrt(s.expected_no_echo * (1.0 - s.expected_no_echo) / n);
    EXPECT_NEAR(s.no_echo, s.expected_no_echo, 4.0 * se) << "alpha " << alpha;
  }
  // far past theta(d) + beta the wall never answers
  EXPECT_EQ(incidence(70.0, 300).no_echo, 1.0);
}

}  // namespace
}  // namespace pss

namespace pss {
namespace {

TEST(SensorSimulator, SeesDynamicObstaclesTheModelDoesNotKnow) {
  const auto world = test::box_room(12.0f, 4.0f);
  SensorSimulator sim(*world);
  const Pose2 pose{2.0, 2.0, 0.0};
  const DynamicObstacle person{{5.0, 2.0}, 0.25};
  SensorReadings r;
  sim.scan(pose, nullptr, r, std::span<const DynamicObstacle>(&person, 1));
  // the front laser (mounted 0.2 m ahead) sees the person's near side straight ahead
  EXPECT_NEAR(r.lasers[0].ranges[180], 5.0 - 0.25 - 2.2, 1e-4);  // float rays
  // the sonar facing forward (mounted on the 0.26 m rim) too, and every time: clothing echoes
  EXPECT_NEAR(r.sonars[0].range, 5.0 - 0.25 - 2.26, 1e-3);  // the cone's nearest ray, float
  for (int seed = 0; seed < 50; ++seed) {
    Rng rng(seed);
    sim.scan(pose, &rng, r, std::span<const DynamicObstacle>(&person, 1));
    EXPECT_TRUE(std::isfinite(r.sonars[0].range)) << seed;
  }
  // without the person the wall 9.7 m ahead is out of sonar range
  sim.scan(pose, nullptr, r);
  EXPECT_TRUE(std::isinf(r.sonars[0].range));
}

}  // namespace
}  // namespace pss
