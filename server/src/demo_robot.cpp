// The demo robot of `pss serve --demo` (see demo_robot.hpp).
#include "pss/server/demo_robot.hpp"

#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>

#include "pss/predictor/reference_robot.hpp"
#include "pss/predictor/rng.hpp"
#include "pss/server/service.hpp"

namespace pss {

DemoRobot::DemoRobot(Service& service, const World& world, const ValueIterationPlanner& planner,
                     Mission mission, DemoOptions options)
    : service_(service),
      world_(world),
      planner_(planner),
      mission_(std::move(mission)),
      options_(std::move(options)) {
  thread_ = std::thread([this] { run(); });
}

DemoRobot::~DemoRobot() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool DemoRobot::sleep_until_robot_time(double t) {
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    const double wait = t - service_.now();
    if (wait <= 0) return true;
    wake_.wait_for(lock, std::chrono::duration<double>(std::min(wait, 0.5)));
  }
  return false;
}

void DemoRobot::run() {
  try {
    ReferenceParams params;
    params.robot_id = options_.robot;
    const ReferenceRun run =
        simulate_reference_robot(world_, planner_, mission_, params, options_.seed);
    if (run.syncs.empty()) return;
    Rng rng(options_.seed);
    const std::optional<std::string> token = service_.options().sync_token;
    // each lap: the run's stamps moved to start now on the service's clock; packets are
    // numbered as they are sent, so a lost one leaves a gap in seq
    std::uint64_t packet = 0;
    for (;;) {
      const double shift = service_.now() - run.syncs.front().stamp;
      double next_post = run.syncs.front().stamp;
      for (const SyncMessage& original : run.syncs) {
        if (original.stamp < next_post) continue;
        next_post = original.stamp + options_.period;
        SyncMessage m = original;
        m.stamp += shift;
        m.seq = packet++;
        if (!sleep_until_robot_time(m.stamp)) return;
        if (rng.uniform() < options_.loss) continue;  // lost on the way
        try {
          service_.submit_sync(options_.robot, to_json(m).dump(), token, "demo");
        } catch (const std::exception& e) {
          std::cerr << "pss serve: demo robot: " << e.what() << "\n";
        }
      }
      if (!sleep_until_robot_time(service_.now() + options_.period)) return;
    }
  } catch (const std::exception& e) {
    std::cerr << "pss serve: demo robot stopped: " << e.what() << "\n";
  }
}

}  // namespace pss
