#include "pss/bridge/vda5050_bridge.hpp"

namespace pss::bridge {

void Vda5050Bridge::on_state(std::string_view topic, std::string_view payload) {
  StateTranslation t = translate_state(payload);
  {
    const std::lock_guard lock(mutex_);
    ++received_;
    if (t.sync) {
      robots_.insert(t.sync->robot);
      without_velocity_ += t.without_velocity ? 1 : 0;
    } else {
      ++skipped_[static_cast<std::size_t>(t.reason)];
    }
  }
  if (!t.sync) {
    log_.limited(std::string("skip ") + to_string(t.reason),
                 "skipped a state on " + std::string(topic.substr(0, 200)) + ": " +
                     to_string(t.reason) + " (" + t.detail + ")");
    return;
  }
  sender_.send(std::move(*t.sync));
}

nlohmann::ordered_json Vda5050Bridge::status() const {
  nlohmann::ordered_json j;
  {
    const std::lock_guard lock(mutex_);
    j["received"] = received_;
    nlohmann::ordered_json skipped = nlohmann::ordered_json::object();
    std::uint64_t total = 0;
    for (const SkipReason r : kSkipReasons) {
      skipped[to_string(r)] = skipped_[static_cast<std::size_t>(r)];
      total += skipped_[static_cast<std::size_t>(r)];
    }
    j["skipped_total"] = total;
    j["skipped"] = std::move(skipped);
    j["without_velocity"] = without_velocity_;
    j["robots"] = robots_.size();
  }
  j["sender"] = to_json(sender_.counters());
  return j;
}

nlohmann::ordered_json to_json(const SenderCounters& c) {
  return {{"queued", c.queued},   {"accepted", c.accepted},
          {"dropped", c.dropped}, {"rejected", c.rejected},
          {"failed", c.failed},   {"superseded", c.superseded},
          {"pending", c.pending}, {"server_reachable", c.server_reachable}};
}

}  // namespace pss::bridge
