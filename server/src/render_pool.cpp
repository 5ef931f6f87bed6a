// The render worker pool and the frame cache (see render_pool.hpp).
#include "pss/server/render_pool.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <new>
#include <optional>

#include "pss/predictor/world.hpp"
#include "pss/renderer/image.hpp"
#include "pss/renderer/jpeg.hpp"
#include "pss/renderer/renderer.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/service.hpp"

namespace pss {

namespace {
std::size_t mapped_size(std::size_t bytes) {
  static const std::size_t page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  return (bytes + page - 1) / page * page;
}
}  // namespace

template <typename T>
T* MappedAllocator<T>::allocate(std::size_t n) {
  void* p = ::mmap(nullptr, mapped_size(n * sizeof(T)), PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  return static_cast<T*>(p);
}

template <typename T>
void MappedAllocator<T>::deallocate(T* p, std::size_t n) {
  ::munmap(p, mapped_size(n * sizeof(T)));
}

template struct MappedAllocator<std::uint8_t>;

FramePtr FrameCache::get(const std::string& key) {
  const std::lock_guard lock(mutex_);
  const FramePtr* frame = lru_.get(key);
  return frame == nullptr ? nullptr : *frame;
}

void FrameCache::put(const std::string& key, FramePtr frame) {
  const std::lock_guard lock(mutex_);
  const std::size_t size = frame->size() + key.size();
  if (size > capacity_) return;
  lru_.put(key, std::move(frame), size);
  lru_.shrink_to(capacity_);
}

std::size_t FrameCache::bytes() const {
  const std::lock_guard lock(mutex_);
  return lru_.cost();
}

std::size_t FrameCache::entries() const {
  const std::lock_guard lock(mutex_);
  return lru_.size();
}

RenderPool::RenderPool(const World& world, RenderPoolOptions options, Metrics& metrics)
    : world_(world),
      options_(options),
      metrics_(metrics),
      cache_(static_cast<std::size_t>(options.cache_mib * 1024.0 * 1024.0)) {
  if (options_.threads < 1) throw Error("--render-threads: expected at least 1");
  std::vector<std::future<void>> started;
  for (int i = 0; i < options_.threads; ++i) {
    std::promise<void> p;
    started.push_back(p.get_future());
    workers_.emplace_back([this, p = std::move(p)]() mutable { work(std::move(p)); });
  }
  try {
    for (auto& f : started) f.get();
  } catch (...) {
    {
      const std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
    throw;
  }
  metrics_.set_queue_depth([this] { return queue_depth(); });
}

RenderPool::~RenderPool() {
  metrics_.set_queue_depth(nullptr);
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
  for (auto& [client, queue] : queues_)
    for (auto& p : queue)
      p.promise.set_exception(std::make_exception_ptr(Error("server stopping")));
}

std::size_t RenderPool::queue_depth() const {
  const std::lock_guard lock(mutex_);
  return waiting_;
}

std::shared_future<FramePtr> RenderPool::frame(const std::string& key,
                                               const std::function<FrameJob()>& job,
                                               const std::string& client) {
  if (FramePtr hit = cache_.get(key)) {
    metrics_.count_frame_cache(true);
    std::promise<FramePtr> ready;
    ready.set_value(std::move(hit));
    return ready.get_future().share();
  }
  metrics_.count_frame_cache(false);
  std::unique_lock lock(mutex_);
  if (const auto it = in_flight_.find(key); it != in_flight_.end()) return it->second;
  // the queue's capacity, and the client's share of it: beyond its share a client may only use
  // what nobody else waits for, and a client within its share takes the place of the newest job
  // of the client with the most waiting when the queue is full
  const std::size_t share = std::max<std::size_t>(1, options_.queue_capacity / 4);
  auto& queue = queues_[client];
  const bool others_waiting = waiting_ > queue.size();
  std::optional<Pending> displaced;
  if (waiting_ >= options_.queue_capacity && queue.size() < share) {
    auto heaviest = queues_.end();
    for (auto it = queues_.begin(); it != queues_.end(); ++it)
      if (heaviest == queues_.end() || it->second.size() > heaviest->second.size()) heaviest = it;
    if (heaviest != queues_.end() && heaviest->second.size() > share) {
      displaced = std::move(heaviest->second.back());
      heaviest->second.pop_back();
      in_flight_.erase(displaced->key);
      --waiting_;
    }
  }
  if (waiting_ >= options_.queue_capacity || (queue.size() >= share && others_waiting)) {
    const std::size_t mine = queue.size();
    if (queue.empty()) queues_.erase(client);
    lock.unlock();
    metrics_.count_render_rejected();
    throw ServiceError(503, mine >= share ? "this client has " + std::to_string(mine) +
                                                " frames waiting already; retry shortly"
                                          : std::string("the render queue is full; retry shortly"));
  }
  Pending pending{key, job(), {}};
  auto future = pending.promise.get_future().share();
  in_flight_.emplace(key, future);
  if (queue.empty()) turns_.push_back(client);
  queue.push_back(std::move(pending));
  ++waiting_;
  lock.unlock();
  if (displaced) {
    metrics_.count_render_rejected();
    displaced->promise.set_exception(std::make_exception_ptr(
        ServiceError(503, "the render queue is full; this client had the most waiting")));
  }
  wake_.notify_one();
  return future;
}

void RenderPool::work(std::promise<void> started) {
  std::unique_ptr<Renderer> renderer;
  try {
    renderer = std::make_unique<Renderer>(options_.backend);
    started.set_value();
  } catch (...) {
    started.set_exception(std::current_exception());
    return;
  }
  for (;;) {
    std::unique_lock lock(mutex_);
    wake_.wait(lock, [&] { return stopping_ || waiting_ > 0; });
    if (stopping_) return;
    // the next client's oldest job; the client goes to the back of the line
    const std::string client = std::move(turns_.front());
    turns_.pop_front();
    auto& queue = queues_.at(client);
    Pending p = std::move(queue.front());
    queue.pop_front();
    --waiting_;
    if (queue.empty())
      queues_.erase(client);
    else
      turns_.push_back(client);
    lock.unlock();

    // draw, encode, cache, then let the waiting requests go
    const auto begin = std::chrono::steady_clock::now();
    try {
      const Image image =
          renderer->render(world_, p.job.scene, p.job.camera, p.job.width, p.job.height);
      const std::vector<std::uint8_t> encoded =
          p.job.format == FrameFormat::jpeg ? encode_jpeg(image, p.job.quality) : encode_png(image);
      auto frame = std::make_shared<const FrameBytes>(encoded.begin(), encoded.end());
      metrics_.record_frame(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count());
      if (p.job.cache) cache_.put(p.key, frame);
      lock.lock();
      in_flight_.erase(p.key);
      lock.unlock();
      p.promise.set_value(std::move(frame));
    } catch (...) {
      lock.lock();
      in_flight_.erase(p.key);
      lock.unlock();
      p.promise.set_exception(std::current_exception());
    }
  }
}

}  // namespace pss
