// Paced frame streams (DESIGN.md, "Streams"), independent of HTTP. Viewers of the same robot,
// camera, size, predictor, overlays and quality share a channel, and a channel renders one frame
// per tick for all of them: whichever viewer is due first renders it (through the render pool,
// so no worker waits for a client) and the others take the same frame. Ticks lie on a grid of
// the steady clock (k / fps), so viewers at one rate always meet on the same ticks, and a
// viewer at a lower rate takes every n-th frame of a faster one. A viewer that falls behind
// (its client reads slowly) skips the ticks it missed instead of queueing frames; a client that
// stops reading blocks only its own connection until the HTTP write timeout drops it.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "pss/server/render_pool.hpp"

namespace pss {

// One frame of a channel.
struct StreamFrame {
  FramePtr bytes;         // the encoded frame
  double t = 0.0;         // the robot time it shows
  std::uint64_t seq = 0;  // the channel's frame number, from 1
};

// Renders the channel's frame now. Throws ServiceError: 404 ends the channel's streams (the
// robot is gone); anything else skips the tick.
using StreamRenderer = std::function<StreamFrame()>;

struct StreamHubOptions {
  std::size_t max_streams = 32;  // open streams at most; one more answers 503
  double max_fps = 30.0;
};

struct StreamCounters {
  std::uint64_t opened = 0, refused = 0;  // streams opened, refused (beyond max_streams)
  std::uint64_t rendered = 0;             // frames rendered for channels
  std::uint64_t delivered = 0;            // frames handed to viewers
  std::uint64_t skipped = 0;              // ticks viewers missed (late renders, slow clients)
  std::uint64_t failed = 0;               // renders that failed (the tick was skipped)
};

class StreamHub {
 public:
  class Stream;

  explicit StreamHub(StreamHubOptions options = {});
  ~StreamHub();
  StreamHub(const StreamHub&) = delete;
  StreamHub& operator=(const StreamHub&) = delete;

  // Opens a stream of channel `key` at `fps` (0 < fps <= max_fps); `render` draws the channel's
  // frames when this stream creates the channel. Throws ServiceError 400 for a bad fps, 503
  // when max_streams are open or the hub is stopping.
  std::unique_ptr<Stream> open(const std::string& key, double fps, StreamRenderer render);

  // Every stream's next() returns nothing from now on.
  void stop();

  std::size_t active() const;
  std::size_t channels() const;
  StreamCounters counters() const;
  // the counters and the open streams in the Prometheus text format (pss_streams_active, ...)
  std::string prometheus() const;
  const StreamHubOptions& options() const { return options_; }

 private:
  struct Channel;
  using Clock = std::chrono::steady_clock;

  StreamHubOptions options_;
  mutable std::mutex mutex_;  // guards everything below and every channel
  std::map<std::string, std::shared_ptr<Channel>> channels_;
  std::size_t active_ = 0;
  bool stopping_ = false;
  StreamCounters counters_;
};

// One viewer's stream; closing it (the destructor) frees its slot.
class StreamHub::Stream {
 public:
  ~Stream();
  Stream(const Stream&) = delete;
  Stream& operator=(const Stream&) = delete;

  // Waits for the next tick and returns the channel's frame for it; nothing when the hub
  // stops or the channel ended.
  std::optional<StreamFrame> next();
  double fps() const { return 1.0 / period_; }

 private:
  friend class StreamHub;
  Stream(StreamHub& hub, std::shared_ptr<Channel> channel, std::string key, double fps);

  StreamHub& hub_;
  std::shared_ptr<Channel> channel_;
  std::string key_;
  double period_;               // seconds
  Clock::time_point due_;       // when the next frame is due
  std::uint64_t last_seq_ = 0;  // the last frame handed out
};

}  // namespace pss
