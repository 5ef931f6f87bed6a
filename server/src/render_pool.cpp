// The render worker pool and the frame cache (see render_pool.hpp).
#include "pss/server/render_pool.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <chrono>
#include <new>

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
  const auto it = index_.find(key);
  if (it == index_.end()) return nullptr;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->second;
}

void FrameCache::put(const std::string& key, FramePtr frame) {
  const std::lock_guard lock(mutex_);
  const std::size_t size = frame->size() + key.size();
  if (size > capacity_) return;
  if (const auto it = index_.find(key); it != index_.end()) {
    bytes_ -= it->second->second->size() + key.size();
    lru_.erase(it->second);
    index_.erase(it);
  }
  lru_.emplace_front(key, std::move(frame));
  index_[key] = lru_.begin();
  bytes_ += size;
  while (bytes_ > capacity_) {
    const auto& last = lru_.back();
    bytes_ -= last.second->size() + last.first.size();
    index_.erase(last.first);
    lru_.pop_back();
  }
}

std::size_t FrameCache::bytes() const {
  const std::lock_guard lock(mutex_);
  return bytes_;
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
  for (auto& p : queue_) p.promise.set_exception(std::make_exception_ptr(Error("server stopping")));
}

std::size_t RenderPool::queue_depth() const {
  const std::lock_guard lock(mutex_);
  return queue_.size();
}

std::shared_future<FramePtr> RenderPool::frame(const std::string& key,
                                               const std::function<FrameJob()>& job) {
  if (FramePtr hit = cache_.get(key)) {
    metrics_.count_frame_cache(true);
    std::promise<FramePtr> ready;
    ready.set_value(std::move(hit));
    return ready.get_future().share();
  }
  metrics_.count_frame_cache(false);
  std::unique_lock lock(mutex_);
  if (const auto it = in_flight_.find(key); it != in_flight_.end()) return it->second;
  if (queue_.size() >= options_.queue_capacity) {
    lock.unlock();
    metrics_.count_render_rejected();
    throw ServiceError(503, "the render queue is full; retry shortly");
  }
  Pending pending{key, job(), {}};
  auto future = pending.promise.get_future().share();
  in_flight_.emplace(key, future);
  queue_.push_back(std::move(pending));
  lock.unlock();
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
    wake_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (stopping_) return;
    Pending p = std::move(queue_.front());
    queue_.pop_front();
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
