// Rendering off the request threads: a pool of render workers, each owning its own Renderer and
// so its own GL context (one context per thread, see gl_context.hpp), fed from a bounded queue
// that is fair across clients: each client (its address) has a queue of its own, the workers
// take from the clients in turn, a client beyond a quarter of the capacity may only use what
// nobody else waits for, and when the queue is full a client within its quarter takes the place
// of the newest job of the client with the most waiting (that request answers 503). A full queue
// answers ServiceError 503 at once instead of growing the latency without bound. Encoded frames
// (PNG or JPEG) are cached by key (robot, sync, quantised time, camera, size, predictor, format)
// in an LRU bounded in bytes, and identical requests that arrive while the frame is being drawn
// wait for that one render instead of queueing another.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "pss/predictor/lru_cache.hpp"
#include "pss/predictor/scene.hpp"
#include "pss/renderer/gl_context.hpp"

namespace pss {

class World;
class Metrics;

// Pages mapped for each buffer and unmapped when it is freed: cached frames live long and
// interleaved with the renderer's short-lived buffers they would pin heap pages (the resident
// size would creep up under load far beyond the cache's bound); mapped, they cannot.
template <typename T>
struct MappedAllocator {
  using value_type = T;
  MappedAllocator() = default;
  template <typename U>
  MappedAllocator(const MappedAllocator<U>&) {}
  T* allocate(std::size_t n);
  void deallocate(T* p, std::size_t n);
  bool operator==(const MappedAllocator&) const { return true; }
};

// one encoded frame, PNG or JPEG
using FrameBytes = std::vector<std::uint8_t, MappedAllocator<std::uint8_t>>;
using FramePtr = std::shared_ptr<const FrameBytes>;

// LRU of encoded frames, bounded by their total size (plus their keys).
class FrameCache {
 public:
  explicit FrameCache(std::size_t capacity_bytes) : capacity_(capacity_bytes) {}
  FramePtr get(const std::string& key);
  void put(const std::string& key, FramePtr png);
  std::size_t bytes() const;
  std::size_t entries() const;
  std::size_t capacity() const { return capacity_; }

 private:
  mutable std::mutex mutex_;
  std::size_t capacity_;
  LruCache<std::string, FramePtr> lru_;  // cost: the frame's and the key's size
};

enum class FrameFormat { png, jpeg };

// What one worker draws, and how it is encoded.
struct FrameJob {
  Scene scene;
  std::string camera;
  int width = 640;
  int height = 480;
  FrameFormat format = FrameFormat::png;
  int quality = 80;   // JPEG quality 1..100
  bool cache = true;  // false: a frame nobody asks for again (a stream's), shared only in flight
};

struct RenderPoolOptions {
  int threads = 2;
  GlBackend backend = GlBackend::osmesa;
  std::size_t queue_capacity = 32;  // jobs waiting (not counting those being drawn); a client
                                    // may have a quarter of them (at least one) waiting
  double cache_mib = 32.0;
};

class RenderPool {
 public:
  // Starts the workers and waits until each has its GL context; throws pss::Error when a
  // context cannot be created. `world` must outlive the pool.
  RenderPool(const World& world, RenderPoolOptions options, Metrics& metrics);
  ~RenderPool();
  RenderPool(const RenderPool&) = delete;
  RenderPool& operator=(const RenderPool&) = delete;

  // The encoded frame for `key`: cached, shared with an identical render in flight, or drawn from
  // job() by a worker, queued as `client`'s. Throws ServiceError 503 when the queue, or the
  // client's share of it, is full. The future throws pss::Error when the render fails (an
  // unknown camera, say).
  std::shared_future<FramePtr> frame(const std::string& key, const std::function<FrameJob()>& job,
                                     const std::string& client = {});

  std::size_t queue_depth() const;
  const FrameCache& cache() const { return cache_; }
  const RenderPoolOptions& options() const { return options_; }

 private:
  struct Pending {
    std::string key;
    FrameJob job;
    std::promise<FramePtr> promise;
  };
  void work(std::promise<void> started);

  const World& world_;
  RenderPoolOptions options_;
  Metrics& metrics_;
  FrameCache cache_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::map<std::string, std::deque<Pending>> queues_;  // by client, none empty
  std::deque<std::string> turns_;  // the clients with jobs waiting, the next to be served first
  std::size_t waiting_ = 0;
  std::unordered_map<std::string, std::shared_future<FramePtr>> in_flight_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace pss
