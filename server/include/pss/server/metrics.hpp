// Service metrics in the Prometheus text exposition format: HTTP requests by route and status,
// request latency histograms per route, sync messages accepted / dropped as stale / refused per
// transport, bad UDP datagrams, the render queue depth, the frame render time, the streams and
// the gauges and counters other parts register (robots, connections). Thread-safe; one Metrics
// object is shared by the HTTP server, the UDP intake and the render pool.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <string_view>
#include <utility>

namespace pss {

// Fixed-bucket latency histogram (seconds), cumulative as Prometheus wants it.
class Histogram {
 public:
  static constexpr std::array<double, 14> kBounds = {
      0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0};
  void observe(double seconds);
  // lines "NAME_bucket{LABELS,le=".."} N", NAME_sum, NAME_count; labels may be empty
  void write(std::string& out, const std::string& name, const std::string& labels) const;
  std::uint64_t count() const { return count_; }

 private:
  std::array<std::uint64_t, kBounds.size()> buckets_{};  // not cumulative
  std::uint64_t count_ = 0;
  double sum_ = 0.0;
};

enum class SyncOutcome { accepted, stale, refused };

class Metrics {
 public:
  void record_request(std::string_view route, int status, double seconds);
  void count_sync(std::string_view transport, SyncOutcome outcome);
  void count_bad_datagram();
  void record_frame(double seconds);
  void count_frame_cache(bool hit);
  void count_render_rejected();
  // called when the metrics are written: the number of render jobs waiting
  void set_queue_depth(std::function<std::size_t()> depth);
  // more exposition text (the MJPEG streams' metrics), called when the metrics are written, outside
  // the metrics' own lock; null removes it, waiting for a reading in progress
  void set_stream_metrics(std::function<std::string()> text);
  // the same for another part (the Foxglove server), under its own key
  void set_text_metrics(const std::string& key, std::function<std::string()> text);
  // A gauge read when the metrics are written (outside the metrics' own lock, so it may take
  // other locks); a null `value` removes it, waiting for a reading in progress.
  void set_gauge(const std::string& name, const std::string& help, std::function<double()> value);
  // a counter of its own, made on first use
  void add_counter(const std::string& name, const std::string& help, std::uint64_t n = 1);
  std::uint64_t counter(const std::string& name) const;

  std::uint64_t requests(std::string_view route, int status) const;
  std::uint64_t syncs(std::string_view transport, SyncOutcome outcome) const;
  std::uint64_t bad_datagrams() const;

  // the whole exposition, "# HELP"/"# TYPE" lines included
  std::string prometheus() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::pair<std::string, int>, std::uint64_t> requests_;
  std::map<std::string, Histogram> latency_;
  std::map<std::pair<std::string, SyncOutcome>, std::uint64_t> syncs_;
  std::uint64_t bad_datagrams_ = 0;
  Histogram frame_time_;
  std::uint64_t cache_hits_ = 0, cache_misses_ = 0, render_rejected_ = 0;
  std::map<std::string, std::pair<std::string, std::uint64_t>> counters_;  // name: help, value
  // the gauges, under their own lock (held while they are read)
  mutable std::shared_mutex gauges_mutex_;
  std::function<std::size_t()> queue_depth_;
  std::function<std::string()> stream_metrics_;
  std::map<std::string, std::function<std::string()>> text_metrics_;
  std::map<std::string, std::pair<std::string, std::function<double()>>> gauges_;
};

}  // namespace pss
