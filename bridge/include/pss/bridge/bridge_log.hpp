// What a bridge says on stderr: one line each, prefixed with the command ("pss bridge ros: "),
// thread-safe. A line that could come once a message (a skipped state, a refused sync) is said
// at most once an interval per key; the ones held back are counted and said with the next.
#pragma once

#include <chrono>
#include <map>
#include <mutex>
#include <string>

namespace pss::bridge {

class BridgeLog {
 public:
  explicit BridgeLog(std::string prefix, double interval_s = 10.0)
      : prefix_(std::move(prefix)), interval_(interval_s) {}

  void line(const std::string& text);
  // `text` unless a line of `key` was said less than the interval ago
  void limited(const std::string& key, const std::string& text);

 private:
  struct Held {
    std::chrono::steady_clock::time_point said{};
    std::size_t held = 0;
  };
  std::string prefix_;
  std::chrono::duration<double> interval_;
  std::mutex mutex_;
  std::map<std::string, Held> keys_;
};

}  // namespace pss::bridge
