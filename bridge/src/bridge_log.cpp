#include "pss/bridge/bridge_log.hpp"

#include <iostream>

namespace pss::bridge {

void BridgeLog::line(const std::string& text) {
  const std::lock_guard lock(mutex_);
  std::cerr << prefix_ << text << std::endl;
}

void BridgeLog::limited(const std::string& key, const std::string& text) {
  const auto now = std::chrono::steady_clock::now();
  const std::lock_guard lock(mutex_);
  Held& h = keys_[key];
  if (h.said != std::chrono::steady_clock::time_point{} && now - h.said < interval_) {
    ++h.held;
    return;
  }
  std::cerr << prefix_ << text;
  if (h.held > 0) std::cerr << " (and " << h.held << " more like it)";
  std::cerr << std::endl;
  h.said = now;
  h.held = 0;
}

}  // namespace pss::bridge
