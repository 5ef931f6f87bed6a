#include "pss/predictor/planner_cache.hpp"

#include <cmath>

namespace pss {

ValueFunctionCache::ValueFunctionCache(std::size_t budget_bytes, double bounded_margin)
    : budget_(budget_bytes), bounded_margin_(bounded_margin) {}

bool ValueFunctionCache::covers(const ValueFunction& vf, const Eigen::Vector2d* from) const {
  if (vf.complete()) return true;
  if (from == nullptr) return false;
  const double v = vf.value_at(*from);
  return std::isfinite(v) && v <= vf.bound() - 0.5 * bounded_margin_;
}

void ValueFunctionCache::fit_budget() {
  while (alive_->bytes.load() > budget_ && lru_.size() > 1) lru_.pop_oldest();
}

std::shared_ptr<const ValueFunction> ValueFunctionCache::find(std::size_t key,
                                                              const Eigen::Vector2d* from) {
  // in the cache, else among those still held elsewhere
  std::lock_guard lock(mutex_);
  if (auto* vf = lru_.get(key); vf != nullptr && covers(**vf, from)) {
    ++hits_;
    return *vf;
  }
  if (const auto it = handed_out_.find(key); it != handed_out_.end()) {
    if (auto vf = it->second.lock(); vf != nullptr && covers(*vf, from)) {
      ++hits_;
      lru_.put(key, vf, vf->bytes());
      fit_budget();
      return vf;
    }
  }
  ++misses_;
  return nullptr;
}

std::shared_ptr<const ValueFunction> ValueFunctionCache::insert(
    std::size_t key, const Eigen::Vector2d* from, std::unique_ptr<ValueFunction> computed) {
  // counted while alive (the deleter frees it when the last holder lets go: the weak pointers
  // of handed_out_ keep the deleter itself, so it must not own the value function)
  const std::size_t bytes = computed->bytes();
  std::shared_ptr<Alive> alive = alive_;
  alive->count += 1;
  alive->bytes += bytes;
  std::shared_ptr<const ValueFunction> vf(computed.release(),
                                          [alive, bytes](const ValueFunction* done) {
                                            delete done;
                                            alive->count -= 1;
                                            alive->bytes -= bytes;
                                          });

  // insert (unless another thread was faster with one that covers as much), then keep to the
  // budget
  std::lock_guard lock(mutex_);
  if (auto* old = lru_.get(key); old != nullptr) {
    const ValueFunction& o = **old;
    if ((o.complete() || (!vf->complete() && o.bound() >= vf->bound())) && covers(o, from))
      return *old;
  }
  lru_.put(key, vf, bytes);
  handed_out_[key] = vf;
  // forget those nobody holds any more, now and then
  if (handed_out_.size() > 2 * lru_.size() + 64) {
    std::erase_if(handed_out_, [](const auto& entry) { return entry.second.expired(); });
  }
  fit_budget();
  return vf;
}

ValueIterationPlanner::CacheStats ValueFunctionCache::stats() const {
  std::lock_guard lock(mutex_);
  return {lru_.size(), lru_.cost(), alive_->count.load(), alive_->bytes.load(), hits_, misses_};
}

}  // namespace pss
