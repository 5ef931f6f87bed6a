// Paced, shared frame streams (see stream_hub.hpp).
#include "pss/server/stream_hub.hpp"

#include <cmath>
#include <cstdio>

#include "pss/server/service.hpp"

namespace pss {

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

Clock::time_point at(double s) {
  return Clock::time_point(
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s)));
}

// the first tick of the grid k * period strictly after t
Clock::time_point tick_after(Clock::time_point t, double period) {
  const double k = std::floor(seconds(t) / period + 1e-6) + 1.0;
  return at(k * period);
}

}  // namespace

struct StreamHub::Channel {
  StreamRenderer render;  // set once, called without the lock
  std::condition_variable wake;
  std::size_t streams = 0;
  bool producing = false;  // a stream is rendering the next frame
  bool ended = false;      // the robot is gone: every stream of the channel ends
  std::optional<StreamFrame> latest;
  Clock::time_point latest_started{};  // when the latest frame's render began
  Clock::time_point failed_started{};  // when the last failed render began
  std::uint64_t seq = 0;
};

StreamHub::StreamHub(StreamHubOptions options) : options_(options) {}

StreamHub::~StreamHub() {
  stop();
}

std::unique_ptr<StreamHub::Stream> StreamHub::open(const std::string& key, double fps,
                                                   StreamRenderer render) {
  if (!(std::isfinite(fps) && fps > 0.0 && fps <= options_.max_fps)) {
    char text[96];
    std::snprintf(text, sizeof text, "fps: expected a rate above 0 and at most %g, got %g",
                  options_.max_fps, fps);
    throw ServiceError(400, text);
  }
  const std::lock_guard lock(mutex_);
  if (stopping_) throw ServiceError(503, "the server is stopping");
  if (active_ >= options_.max_streams) {
    ++counters_.refused;
    throw ServiceError(503, "too many streams: " + std::to_string(active_) +
                                " are open (--max-streams " + std::to_string(options_.max_streams) +
                                "); retry later");
  }
  auto& channel = channels_[key];
  if (!channel) {
    channel = std::make_shared<Channel>();
    channel->render = std::move(render);
  }
  ++channel->streams;
  ++active_;
  ++counters_.opened;
  return std::unique_ptr<Stream>(new Stream(*this, channel, key, fps));
}

void StreamHub::stop() {
  const std::lock_guard lock(mutex_);
  stopping_ = true;
  for (auto& [key, channel] : channels_) channel->wake.notify_all();
}

std::size_t StreamHub::active() const {
  const std::lock_guard lock(mutex_);
  return active_;
}

std::size_t StreamHub::channels() const {
  const std::lock_guard lock(mutex_);
  return channels_.size();
}

StreamCounters StreamHub::counters() const {
  const std::lock_guard lock(mutex_);
  return counters_;
}

std::string StreamHub::prometheus() const {
  const std::lock_guard lock(mutex_);
  const auto line = [](std::string& out, const char* name, const char* type, const char* help,
                       std::uint64_t value) {
    out += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " " + type + "\n" +
           name + " " + std::to_string(value) + "\n";
  };
  std::string out;
  line(out, "pss_streams_active", "gauge", "MJPEG streams open now.", active_);
  line(out, "pss_stream_channels", "gauge", "Channels (robot, camera, size, ...) being streamed.",
       channels_.size());
  line(out, "pss_streams_opened_total", "counter", "MJPEG streams opened.", counters_.opened);
  line(out, "pss_streams_refused_total", "counter", "Streams answered 503 (--max-streams).",
       counters_.refused);
  line(out, "pss_stream_frames_rendered_total", "counter", "Frames rendered for channels.",
       counters_.rendered);
  line(out, "pss_stream_frames_delivered_total", "counter", "Frames handed to streams.",
       counters_.delivered);
  line(out, "pss_stream_ticks_skipped_total", "counter",
       "Ticks streams missed (late renders, slow clients).", counters_.skipped);
  line(out, "pss_stream_render_failures_total", "counter", "Stream renders that failed.",
       counters_.failed);
  return out;
}

StreamHub::Stream::Stream(StreamHub& hub, std::shared_ptr<Channel> channel, std::string key,
                          double fps)
    : hub_(hub),
      channel_(std::move(channel)),
      key_(std::move(key)),
      period_(1.0 / fps),
      due_(Clock::now()) {}

StreamHub::Stream::~Stream() {
  const std::lock_guard lock(hub_.mutex_);
  --hub_.active_;
  if (--channel_->streams == 0) {
    const auto it = hub_.channels_.find(key_);
    if (it != hub_.channels_.end() && it->second == channel_) hub_.channels_.erase(it);
  }
}

std::optional<StreamFrame> StreamHub::Stream::next() {
  Channel& ch = *channel_;
  std::unique_lock lock(hub_.mutex_);
  const auto gone = [&] { return hub_.stopping_ || ch.ended; };
  for (;;) {
    // wait for the tick
    ch.wake.wait_until(lock, due_, gone);
    if (gone()) return std::nullopt;

    // the frame of this tick: one begun at most a quarter period before it (the first frame
    // of a stream takes any frame of the last period), being rendered, or rendered here
    const bool first = last_seq_ == 0;
    const auto fresh_after =
        due_ - std::chrono::duration_cast<Clock::duration>(
                   std::chrono::duration<double>(first ? period_ : 0.25 * period_));
    bool failed = false;
    for (;;) {
      if (gone()) return std::nullopt;
      if (ch.latest && ch.latest_started >= fresh_after && ch.latest->seq != last_seq_) break;
      if (ch.failed_started >= fresh_after) {
        failed = true;
        break;
      }
      if (ch.producing) {
        ch.wake.wait(lock);
        continue;
      }
      // render it here, outside the lock; the other streams of the channel wait for it
      ch.producing = true;
      const auto started = Clock::now();
      lock.unlock();
      std::optional<StreamFrame> made;
      int status = 0;
      try {
        made = ch.render();
      } catch (const ServiceError& e) {
        status = e.status();
      } catch (...) {
        status = 500;
      }
      lock.lock();
      ch.producing = false;
      if (made) {
        made->seq = ++ch.seq;
        ch.latest = std::move(made);
        ch.latest_started = started;
        ++hub_.counters_.rendered;
      } else {
        ch.failed_started = started;
        ++hub_.counters_.failed;
        if (status == 404) {
          // a stream opened from now on starts a new channel
          ch.ended = true;
          const auto it = hub_.channels_.find(key_);
          if (it != hub_.channels_.end() && it->second == channel_) hub_.channels_.erase(it);
        }
      }
      ch.wake.notify_all();
    }

    // the next tick of the grid; ticks this stream missed are skipped, not queued
    const auto now = Clock::now();
    due_ = tick_after(due_, period_);
    if (due_ <= now) {
      const auto late = std::chrono::duration<double>(now - due_).count();
      hub_.counters_.skipped += static_cast<std::uint64_t>(late / period_) + 1;
      due_ = tick_after(now, period_);
    }
    if (failed) continue;
    last_seq_ = ch.latest->seq;
    ++hub_.counters_.delivered;
    return *ch.latest;
  }
}

}  // namespace pss
