// Fuzz target: the sync message parser and the service's validation and intake. Every input is
// a sync message body, as HTTP and UDP deliver them. Properties: nothing but pss::Error (or a
// ServiceError) comes out; a parsed message survives to_json and back unchanged; an accepted
// one is the robot's newest and lies within the world and the clock's limit.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>

#include "fuzz_util.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/sync_message.hpp"
#include "pss/predictor/world.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/service.hpp"

namespace {

constexpr double kNow = 1000.0;  // the service's fixed clock

struct Fixture {
  std::unique_ptr<pss::World> world =
      pss::World::load(pss::fuzz::models_dir() / "office" / "world.json");
  pss::ValueIterationPlanner planner{*world};
  pss::Metrics metrics;
  std::unique_ptr<pss::Service> service = [this] {
    pss::ServiceOptions o;
    o.clock = [] { return kNow; };
    o.idle_evict = 0.0;
    o.max_robots = 64;
    return std::make_unique<pss::Service>(*world, planner, o, metrics);
  }();
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

bool same(const pss::SyncMessage& a, const pss::SyncMessage& b) {
  const auto eq = [](double x, double y) { return x == y || (std::isnan(x) && std::isnan(y)); };
  return a.robot == b.robot && eq(a.stamp, b.stamp) && a.seq == b.seq && eq(a.pose.x, b.pose.x) &&
         eq(a.pose.y, b.pose.y) && eq(a.pose.theta, b.pose.theta) && eq(a.v, b.v) &&
         eq(a.omega, b.omega) && eq(a.acceleration.v, b.acceleration.v) &&
         eq(a.acceleration.omega, b.acceleration.omega) &&
         a.goal.has_value() == b.goal.has_value() &&
         (!a.goal || (eq(a.goal->x(), b.goal->x()) && eq(a.goal->y(), b.goal->y())));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Fixture& f = fixture();

  // the parser: a message, or a pss::Error; a message round-trips exactly
  try {
    const pss::SyncMessage m = pss::parse_sync(text);
    PSS_FUZZ_CHECK(std::isfinite(m.stamp) && pss::is_finite(m.pose));
    PSS_FUZZ_CHECK(same(pss::parse_sync(std::string_view(pss::to_json(m).dump())), m));
  } catch (const pss::Error&) {
  }

  // the intake, as UDP delivers it (the robot named in the message) and as HTTP does
  for (const std::string_view robot : {std::string_view(), std::string_view("fuzz")}) {
    try {
      const pss::SyncResult r = f.service->submit_sync(robot, text, std::nullopt, "fuzz");
      if (r.accepted) {
        const auto& m = r.message;
        PSS_FUZZ_CHECK(m.stamp <= kNow + f.service->options().max_future);
        PSS_FUZZ_CHECK(f.world->area().contains(Eigen::Vector2d(m.pose.x, m.pose.y)));
        PSS_FUZZ_CHECK(r.newest_stamp == m.stamp);
      }
    } catch (const pss::ServiceError& e) {
      PSS_FUZZ_CHECK(e.status() == 400 || e.status() == 503);
    }
  }
  return 0;
}
