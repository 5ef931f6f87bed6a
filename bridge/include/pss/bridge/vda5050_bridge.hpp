// `pss bridge vda5050` without its transport: each VDA 5050 state message (from MQTT, or any
// source) becomes one sync for the sender, or is skipped and counted with its reason; status()
// is what the bridge has done so far, as the JSON line it prints.
#pragma once

#include <array>
#include <atomic>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <string_view>

#include "pss/bridge/bridge_log.hpp"
#include "pss/bridge/sync_sender.hpp"
#include "pss/bridge/vda5050_state.hpp"

namespace pss::bridge {

class Vda5050Bridge {
 public:
  Vda5050Bridge(SyncSender& sender, BridgeLog& log) : sender_(sender), log_(log) {}

  // one state message as received on `topic`
  void on_state(std::string_view topic, std::string_view payload);

  // {"received", "skipped": {reason: n, ..}, "without_velocity", "robots", "sender": {..}}
  nlohmann::ordered_json status() const;

 private:
  SyncSender& sender_;
  BridgeLog& log_;
  mutable std::mutex mutex_;
  std::uint64_t received_ = 0, without_velocity_ = 0;
  std::array<std::uint64_t, std::size(kSkipReasons)> skipped_{};
  std::set<std::string> robots_;
};

// the sender's counters as JSON, for the status lines of both bridges
nlohmann::ordered_json to_json(const SenderCounters& c);

}  // namespace pss::bridge
