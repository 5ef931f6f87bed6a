// The section 4 experiment: deterministic whatever the threads, packets a period apart, scored
// by the shared scorer; the navigation mismatch; bad parameters.
#include "pss/predictor/experiment.hpp"

#include <gtest/gtest.h>

#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

class OfficeExperiment : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = World::load(test::office_manifest());
    planner_ = std::make_unique<ValueIterationPlanner>(*world_);
    mission_ = parse_mission(R"({"start":{"x":2.5,"y":0,"theta":0},
        "goals":[{"x":11.25,"y":3.72,"dwell":1}]})",
                             *world_, "m");
    params_.runs = 2;
    params_.reference.people = 1;
  }
  std::unique_ptr<World> world_;
  std::unique_ptr<ValueIterationPlanner> planner_;
  Mission mission_;
  ExperimentParams params_;
};

TEST_F(OfficeExperiment, IsDeterministicWhateverTheThreads) {
  params_.threads = 1;
  const ExperimentResult one = run_experiment(*world_, *planner_, mission_, params_);
  params_.threads = 2;
  const ExperimentResult two = run_experiment(*world_, *planner_, mission_, params_);
  const auto& a = one.evaluation.predictors;
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].name, "pss");
  EXPECT_EQ(a[1].name, "extrapolation");
  EXPECT_EQ(a[0].mean, two.evaluation.predictors[0].mean);
  EXPECT_EQ(a[1].by_gap[5].mean, two.evaluation.predictors[1].by_gap[5].mean);
  // every query sample after the first packet is scored, in 1 s gap bins up to the period
  std::size_t n = 0;
  for (const auto& b : a[0].by_gap) n += b.samples;
  EXPECT_EQ(n, a[0].samples);
  EXPECT_GT(one.length_m, 8.0);
  // the packets that arrived are a subset of the robot's syncs, at least a period apart
  for (const auto& run : one.run_data) {
    for (std::size_t i = 1; i < run.arrived.size(); ++i)
      EXPECT_GE(run.arrived[i].stamp - run.arrived[i - 1].stamp, params_.period - 1e-6);
  }
}

TEST_F(OfficeExperiment, MismatchDrawsTheRobotsOwnNavigationPerRun) {
  params_.evaluation.predictors = {"extrapolation"};
  const ExperimentResult same = run_experiment(*world_, *planner_, mission_, params_);
  params_.reference.mismatch = 0.2;
  const ExperimentResult other = run_experiment(*world_, *planner_, mission_, params_);
  for (int k = 0; k < 2; ++k) {
    const auto& none = same.run_data[k].reference.departures.navigation;
    EXPECT_EQ(none.cruise_speed, 1.0);
    EXPECT_EQ(none.heading_weight, 1.0);
    const auto& drawn = other.run_data[k].reference.departures.navigation;
    for (double f : {drawn.heading_weight, drawn.clearance_weight, drawn.velocity_weight,
                     drawn.safety_margin, drawn.clearance_horizon, drawn.cruise_speed,
                     drawn.turn_rate, drawn.acc_v, drawn.acc_omega, drawn.lookahead}) {
      EXPECT_GE(f, 0.8);
      EXPECT_LE(f, 1.2);
    }
    EXPECT_NE(drawn.cruise_speed, 1.0);
    // the robot drives differently, the mission is the same
    const auto& a = same.run_data[k].reference.truth;
    const auto& b = other.run_data[k].reference.truth;
    bool differs = a.size() != b.size();
    for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
      differs = differs || a[i].pose.x != b[i].pose.x || a[i].pose.y != b[i].pose.y;
    EXPECT_TRUE(differs);
    EXPECT_EQ(other.run_data[k].reference.goals_reached, 1);
  }
}

TEST(Experiment, RejectsBadParameters) {
  const auto world = test::box_room(6.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  const Mission m =
      parse_mission(R"({"start":{"x":1,"y":1},"goals":[{"x":5,"y":3}]})", *world, "m");
  ExperimentParams p;
  p.runs = 0;
  EXPECT_THROW(run_experiment(*world, planner, m, p), Error);
  p.runs = 1;
  p.loss = 1.0;
  EXPECT_THROW(run_experiment(*world, planner, m, p), Error);
}

}  // namespace
}  // namespace pss
