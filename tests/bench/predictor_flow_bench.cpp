// The prediction flow on one core: one dynamic-window decision, a 12.5 s PSS rollout on the
// office (the paper's longest gap, Figure 7), and a `pss predict`-equivalent replay of a
// 20-minute sync log queried at 10 Hz. BM_PredictionError also prints the mean displacement per
// bin of time since the last sync for each predictor on that log (paper Figure 9).
//
// The log is synthetic and made without any of the predictors' code: a robot tours the office
// rooms in a random order along the planner's paths, steered by its own pure-pursuit controller
// at 0.28-0.40 m/s (slower than the B21's data sheet), slowing in turns and dwelling 5 s at
// each room; it sends a sync every 6 s, a quarter of them lost, each with the room it heads for
// as its goal, stamped in Unix time.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>

#include "pss/predictor/dynamic_window.hpp"
#include "pss/predictor/extrapolation.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/pss_predictor.hpp"
#include "pss/predictor/rng.hpp"
#include "pss/predictor/sensors.hpp"
#include "pss/predictor/world.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using test::office;

SyncMessage sync_at(double stamp, const RobotState& s, std::optional<Eigen::Vector2d> goal) {
  SyncMessage m;
  m.robot = "rhino";
  m.stamp = stamp;
  m.pose = s.pose;
  m.v = s.v;
  m.omega = s.omega;
  m.goal = goal;
  return m;
}

void BM_DwaDecision(benchmark::State& state) {
  // sensors once (ray casting is the simulator's cost), then points into the robot frame and
  // the decision each iteration, as PSS does at every decision
  const World& world = office();
  SensorSimulator sensors(world);
  const Pose2 pose{12.0, 0.3, 0.4};  // in the corridor, a door ahead on the left
  const SensorReadings readings = sensors.scan(pose, nullptr);
  DynamicWindow window(world.robot());
  const DwaLimits limits = DwaLimits::of(world.robot().limits);
  for (auto _ : state) {
    window.set_obstacles(readings);
    const DwaDecision d = window.decide(0.4, 0.1, Eigen::Vector2d(2.5, 1.0), limits);
    benchmark::DoNotOptimize(d);
  }
  state.counters["points"] = static_cast<double>(window.obstacle_count());
}
BENCHMARK(BM_DwaDecision)->Unit(benchmark::kMicrosecond);

void BM_PssRollout12s(benchmark::State& state) {
  // warm planner cache: the goal's value function is computed before timing
  const World& world = office();
  const ValueIterationPlanner planner(world);
  const Eigen::Vector2d goal(11.25, 3.72);  // office 3's centre
  planner.value_function(goal);
  PssPredictor predictor(world, planner);
  const SyncMessage m = sync_at(1700000000.0, {{2.5, 0.0, 0.0}, 0.35, 0.0}, goal);
  for (auto _ : state) {
    predictor.sync(m);
    benchmark::DoNotOptimize(predictor.predict(m.stamp + 12.5));
  }
  state.counters["real_time_factor"] = benchmark::Counter(
      12.5 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PssRollout12s)->Unit(benchmark::kMillisecond);

// --- the synthetic log --------------------------------------------------------------------------

struct Log {
  std::vector<std::pair<double, Pose2>> truth;  // every 50 ms
  std::vector<SyncMessage> syncs;
  double start = 0.0, end = 0.0;
};

// the robot's own controller: pure pursuit 0.8 m ahead, slowing in turns and for the goal
Log make_log(const World& world, double seconds, std::uint64_t seed) {
  const ValueIterationPlanner planner(world);
  const std::vector<Eigen::Vector2d> rooms = {
      {2.25, 3.72},   {6.75, 3.72},   {11.25, 3.72},  {15.75, 3.72},  {20.25, 3.72},
      {24.75, 3.72},  {29.25, 3.72},  {33.75, 3.72},  {2.25, -3.72},  {6.75, -3.72},
      {11.25, -3.72}, {15.75, -3.72}, {20.25, -3.72}, {24.75, -3.72}, {29.25, -3.72},
      {33.75, -3.72}, {-2.0, 0.0}};
  Rng rng(seed);
  Log log;
  log.start = 1700000000.0;
  const double dt = 0.05;
  DriveLimits lim = world.robot().limits;
  lim.acc_v = 0.3;
  lim.acc_omega = 1.0;
  RobotState s{*world.start(), 0.0, 0.0};
  double t = 0.0, next_sync = 0.5;
  std::optional<Eigen::Vector2d> goal;
  const auto record = [&] {
    log.truth.emplace_back(log.start + t, s.pose);
    if (t >= next_sync) {
      if (rng.uniform() >= 0.25) log.syncs.push_back(sync_at(log.start + t, s, goal));
      next_sync += 6.0;
    }
  };
  while (t < seconds) {
    // the next room and the path to it
    Eigen::Vector2d room = rooms[static_cast<std::size_t>(rng.uniform() * rooms.size())];
    const auto plan = planner.plan({s.pose.x, s.pose.y}, room);
    if (!plan.reachable || plan.path.size() < 2) continue;
    goal = room;
    const double cruise = rng.uniform(0.28, 0.40);
    // the path every 5 cm; the robot pursues the point 0.6 m ahead of its nearest one
    std::vector<Eigen::Vector2d> dense;
    for (std::size_t i = 0; i + 1 < plan.path.size(); ++i) {
      const double len = (plan.path[i + 1] - plan.path[i]).norm();
      for (double f = 0.0; f < len; f += 0.05)
        dense.push_back(plan.path[i] + f / len * (plan.path[i + 1] - plan.path[i]));
    }
    dense.push_back(plan.path.back());
    std::size_t near = 0;
    for (int guard = 0; guard < 20000 && t < seconds; ++guard) {
      const Eigen::Vector2d p(s.pose.x, s.pose.y);
      for (std::size_t i = near; i < std::min(dense.size(), near + 20); ++i)
        if ((dense[i] - p).norm() < (dense[near] - p).norm()) near = i;
      const Eigen::Vector2d look = dense[std::min(dense.size() - 1, near + 12)];
      const double remaining = (plan.path.back() - p).norm();
      if (remaining < 0.15 && std::abs(s.v) < 0.05) break;
      const Eigen::Vector2d to = look - p;
      const double alpha = wrap_angle(std::atan2(to.y(), to.x()) - s.pose.theta);
      // pursue the point ahead; turn nearly in place when it is far off the heading
      double v_des = cruise * std::max(0.05, std::cos(alpha));
      v_des = std::min(v_des, std::sqrt(2.0 * 0.25 * remaining));
      const double w_des =
          std::abs(alpha) > 0.6
              ? std::clamp(1.2 * alpha, -0.8, 0.8)
              : std::clamp(2.0 * v_des * std::sin(alpha) / std::max(to.norm(), 0.3), -0.8, 0.8);
      const Acceleration a{std::clamp((v_des - s.v) / dt, -lim.acc_v, lim.acc_v),
                           std::clamp((w_des - s.omega) / dt, -lim.acc_omega, lim.acc_omega)};
      s = step_motion(s, a, dt, lim);
      t += dt;
      record();
    }
    // dwell at the room
    s.v = s.omega = 0.0;
    for (int i = 0; i < 100 && t < seconds; ++i) {
      t += dt;
      record();
    }
  }
  log.end = log.start + t;
  return log;
}

const Log& twenty_minutes() {
  static const Log log = [] {
    Log log = make_log(office(), 1200.0, 42);
    // the log and the truth as files, for timing `pss predict` on them
    const std::filesystem::path dir = PSS_TEST_OUTPUT_DIR;
    std::filesystem::create_directories(dir);
    std::ofstream syncs(dir / "flow_syncs.jsonl");
    for (const auto& m : log.syncs) syncs << to_json(m).dump() << "\n";
    std::ofstream truth(dir / "flow_truth.jsonl");
    for (const auto& [t, p] : log.truth)
      truth << nlohmann::json({{"t", t}, {"x", p.x}, {"y", p.y}, {"theta", p.theta}}).dump()
            << "\n";
    return log;
  }();
  return log;
}

// `pss predict` on the log: a fresh planner (its cache fills as goals come), queries at 10 Hz
using Factory = std::function<std::unique_ptr<Predictor>(const ValueIterationPlanner&)>;
std::vector<PredictedState> replay(const Log& log, const Factory& make) {
  const ValueIterationPlanner planner(office());
  const auto predictor = make(planner);
  std::vector<PredictedState> out;
  std::size_t next = 0;
  for (std::int64_t i = 0;; ++i) {
    const double t = log.start + 0.1 * static_cast<double>(i);
    if (t > log.end) break;
    while (next < log.syncs.size() && log.syncs[next].stamp <= t)
      predictor->sync(log.syncs[next++]);
    if (predictor->synced()) out.push_back(predictor->predict(t));
  }
  return out;
}

void BM_ReplayLog20min(benchmark::State& state) {
  const Log& log = twenty_minutes();
  const Factory pss = [](const ValueIterationPlanner& p) {
    return make_predictor("pss", office(), p);
  };
  for (auto _ : state) benchmark::DoNotOptimize(replay(log, pss));
  state.counters["syncs"] = static_cast<double>(log.syncs.size());
}
BENCHMARK(BM_ReplayLog20min)->Unit(benchmark::kMillisecond)->Iterations(1);

// A robot rebuilt from its learning window (after an eviction or a restart, with nothing handed
// on) answering its first request with the spread: it learns the window's syncs, rolls the
// look-ahead's shadows over their pairs, syncs the newest and replays the calibration's pairs
// with the ensemble. An hour of the log's robot is longer than the window.
void BM_RebuildWithSpread(benchmark::State& state) {
  static const Log log = make_log(office(), 3600.0, 7);
  const ValueIterationPlanner planner(office());
  const auto probe = make_predictor("pss", office(), planner);
  const std::size_t window = std::min(probe->learning_window(), log.syncs.size());
  const std::size_t first = log.syncs.size() - window;
  for (auto _ : state) {
    const auto p = make_predictor("pss", office(), planner);
    for (std::size_t i = first; i + 1 < log.syncs.size(); ++i) p->learn(log.syncs[i]);
    p->sync(log.syncs.back());
    p->enable_spread(true);
    benchmark::DoNotOptimize(p->predict(log.syncs.back().stamp + 6.0));
  }
  state.counters["window"] = static_cast<double>(window);
}
BENCHMARK(BM_RebuildWithSpread)->Unit(benchmark::kMillisecond)->Iterations(3);

// the predictors compared, by name
std::vector<std::pair<std::string, Factory>> predictors() {
  std::vector<std::pair<std::string, Factory>> out;
  for (const char* kind : {"extrapolation", "pursuit", "pss"}) {
    out.emplace_back(
        kind, [kind](const ValueIterationPlanner& p) { return make_predictor(kind, office(), p); });
  }
  return out;
}

void BM_PredictionError(benchmark::State& state) {
  const Log& log = twenty_minutes();
  // the truth at time t (50 ms samples, t on the 10 Hz grid lands on one)
  const auto truth_at = [&](double t) {
    const auto it = std::lower_bound(log.truth.begin(), log.truth.end(), t - 1e-6,
                                     [](const auto& a, double b) { return a.first < b; });
    return it == log.truth.end() ? log.truth.back().second : it->second;
  };
  std::map<std::string, std::map<int, std::pair<double, int>>> bins;  // kind -> bin -> sum, n
  for (auto _ : state) {
    for (const auto& [kind, make] : predictors()) {
      for (const auto& p : replay(log, make)) {
        const Pose2 q = truth_at(p.t);
        auto& b = bins[kind][static_cast<int>(p.since_sync / 2.0)];
        b.first += std::hypot(p.pose.x - q.x, p.pose.y - q.y);
        ++b.second;
      }
    }
  }
  std::printf("mean displacement (m) by time since the last sync, %zu syncs\n", log.syncs.size());
  std::printf("%-10s", "since (s)");
  for (const auto& [kind, make] : predictors()) std::printf(" %14s", kind.c_str());
  std::printf(" %8s\n", "n");
  for (const auto& [bin, sum] : bins["pss"]) {
    std::printf("%4d-%-5d", 2 * bin, 2 * bin + 2);
    for (const auto& [kind, make] : predictors())
      std::printf(" %14.3f", bins[kind][bin].first / bins[kind][bin].second);
    std::printf(" %8d\n", sum.second);
  }
}
BENCHMARK(BM_PredictionError)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace pss
