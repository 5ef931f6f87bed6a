// Prometheus text metrics of the service (see metrics.hpp).
#include "pss/server/metrics.hpp"

#include "format.hpp"

namespace pss {

namespace {

const char* outcome_name(SyncOutcome o) {
  switch (o) {
    case SyncOutcome::accepted:
      return "accepted";
    case SyncOutcome::stale:
      return "stale";
    case SyncOutcome::refused:
      return "refused";
  }
  return "refused";
}

}  // namespace

void Histogram::observe(double seconds) {
  ++count_;
  sum_ += seconds;
  for (std::size_t i = 0; i < kBounds.size(); ++i) {
    if (seconds <= kBounds[i]) {
      ++buckets_[i];
      return;
    }
  }
}

void Histogram::write(std::string& out, const std::string& name, const std::string& labels) const {
  const std::string sep = labels.empty() ? "" : ",";
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i < kBounds.size(); ++i) {
    cumulative += buckets_[i];
    out += name + "_bucket{" + labels + sep + "le=\"" + format_exact(kBounds[i]) + "\"} " +
           std::to_string(cumulative) + "\n";
  }
  out += name + "_bucket{" + labels + sep + "le=\"+Inf\"} " + std::to_string(count_) + "\n";
  const std::string braces = labels.empty() ? "" : "{" + labels + "}";
  out += name + "_sum" + braces + " " + format_exact(sum_) + "\n";
  out += name + "_count" + braces + " " + std::to_string(count_) + "\n";
}

void Metrics::record_request(std::string_view route, int status, double seconds) {
  const std::lock_guard lock(mutex_);
  ++requests_[{std::string(route), status}];
  latency_[std::string(route)].observe(seconds);
}

void Metrics::count_sync(std::string_view transport, SyncOutcome outcome) {
  const std::lock_guard lock(mutex_);
  ++syncs_[{std::string(transport), outcome}];
}

void Metrics::count_bad_datagram() {
  const std::lock_guard lock(mutex_);
  ++bad_datagrams_;
}

void Metrics::record_frame(double seconds) {
  const std::lock_guard lock(mutex_);
  frame_time_.observe(seconds);
}

void Metrics::count_frame_cache(bool hit) {
  const std::lock_guard lock(mutex_);
  ++(hit ? cache_hits_ : cache_misses_);
}

void Metrics::count_render_rejected() {
  const std::lock_guard lock(mutex_);
  ++render_rejected_;
}

void Metrics::set_queue_depth(std::function<std::size_t()> depth) {
  const std::unique_lock lock(gauges_mutex_);
  queue_depth_ = std::move(depth);
}

void Metrics::set_stream_metrics(std::function<std::string()> text) {
  const std::unique_lock lock(gauges_mutex_);
  stream_metrics_ = std::move(text);
}

void Metrics::set_text_metrics(const std::string& key, std::function<std::string()> text) {
  const std::unique_lock lock(gauges_mutex_);
  if (text)
    text_metrics_[key] = std::move(text);
  else
    text_metrics_.erase(key);
}

void Metrics::set_gauge(const std::string& name, const std::string& help,
                        std::function<double()> value) {
  const std::unique_lock lock(gauges_mutex_);
  if (value)
    gauges_[name] = {help, std::move(value)};
  else
    gauges_.erase(name);
}

void Metrics::add_counter(const std::string& name, const std::string& help, std::uint64_t n) {
  const std::lock_guard lock(mutex_);
  auto& c = counters_[name];
  if (c.first.empty()) c.first = help;
  c.second += n;
}

std::uint64_t Metrics::counter(const std::string& name) const {
  const std::lock_guard lock(mutex_);
  const auto it = counters_.find(name);
  return it == counters_.end() ? 0 : it->second.second;
}

std::uint64_t Metrics::requests(std::string_view route, int status) const {
  const std::lock_guard lock(mutex_);
  const auto it = requests_.find({std::string(route), status});
  return it == requests_.end() ? 0 : it->second;
}

std::uint64_t Metrics::syncs(std::string_view transport, SyncOutcome outcome) const {
  const std::lock_guard lock(mutex_);
  const auto it = syncs_.find({std::string(transport), outcome});
  return it == syncs_.end() ? 0 : it->second;
}

std::uint64_t Metrics::bad_datagrams() const {
  const std::lock_guard lock(mutex_);
  return bad_datagrams_;
}

std::string Metrics::prometheus() const {
  // the gauges first, without the counters' lock: they may take locks of their own (a session's)
  // that are held while counting
  std::string gauges;
  std::size_t queue_depth = 0;
  {
    const std::shared_lock lock(gauges_mutex_);
    queue_depth = queue_depth_ ? queue_depth_() : 0;
    for (const auto& [name, g] : gauges_) {
      gauges += "# HELP " + name + " " + g.first + "\n# TYPE " + name + " gauge\n";
      gauges += name + " " + format_exact(g.second()) + "\n";
    }
    if (stream_metrics_) gauges += stream_metrics_();
    for (const auto& [key, text] : text_metrics_) gauges += text();
  }
  const std::lock_guard lock(mutex_);
  std::string out;
  out += "# HELP pss_http_requests_total HTTP requests by route and status.\n";
  out += "# TYPE pss_http_requests_total counter\n";
  for (const auto& [key, n] : requests_)
    out += "pss_http_requests_total{route=\"" + key.first + "\",status=\"" +
           std::to_string(key.second) + "\"} " + std::to_string(n) + "\n";
  out += "# HELP pss_http_request_seconds HTTP request latency by route.\n";
  out += "# TYPE pss_http_request_seconds histogram\n";
  for (const auto& [route, h] : latency_)
    h.write(out, "pss_http_request_seconds", "route=\"" + route + "\"");
  out += "# HELP pss_syncs_total Sync messages by transport and outcome.\n";
  out += "# TYPE pss_syncs_total counter\n";
  for (const auto& [key, n] : syncs_)
    out += "pss_syncs_total{transport=\"" + key.first + "\",outcome=\"" + outcome_name(key.second) +
           "\"} " + std::to_string(n) + "\n";
  out += "# HELP pss_udp_bad_datagrams_total UDP datagrams dropped as unreadable.\n";
  out += "# TYPE pss_udp_bad_datagrams_total counter\n";
  out += "pss_udp_bad_datagrams_total " + std::to_string(bad_datagrams_) + "\n";
  out += "# HELP pss_render_queue_depth Render jobs waiting for a worker.\n";
  out += "# TYPE pss_render_queue_depth gauge\n";
  out += "pss_render_queue_depth " + std::to_string(queue_depth) + "\n";
  out += "# HELP pss_render_rejected_total Frame requests answered 503 (queue full).\n";
  out += "# TYPE pss_render_rejected_total counter\n";
  out += "pss_render_rejected_total " + std::to_string(render_rejected_) + "\n";
  out += "# HELP pss_frame_cache_total Frame cache lookups by result.\n";
  out += "# TYPE pss_frame_cache_total counter\n";
  out += "pss_frame_cache_total{result=\"hit\"} " + std::to_string(cache_hits_) + "\n";
  out += "pss_frame_cache_total{result=\"miss\"} " + std::to_string(cache_misses_) + "\n";
  out += "# HELP pss_frame_seconds Time to render and encode one frame.\n";
  out += "# TYPE pss_frame_seconds histogram\n";
  frame_time_.write(out, "pss_frame_seconds", "");
  for (const auto& [name, c] : counters_) {
    out += "# HELP " + name + " " + c.first + "\n# TYPE " + name + " counter\n";
    out += name + " " + std::to_string(c.second) + "\n";
  }
  return out + gauges;
}

}  // namespace pss
