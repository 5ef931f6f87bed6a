// The planner's value-function cache (see planner.hpp's file comment): value functions by goal
// cell, thread-safe. Its budget counts every value function it handed out that is still alive,
// cached or only held by a caller: the least recently used cached ones go while the total exceeds
// it (the newest stays), and one still held elsewhere is handed out again instead of computed
// twice; one nobody holds is freed at once, whatever the cache still knows of it.
//
// A request names a goal cell and, for a robot at `from`, its start: a value function serves
// when it is complete, or when it covers `from` with half the bounded margin to spare. Internal
// to ValueIterationPlanner; a type of its own so that it has a test of its own.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstddef>
#include <memory>
#include <mutex>
#include <unordered_map>

#include "pss/predictor/lru_cache.hpp"
#include "pss/predictor/planner.hpp"

namespace pss {

class ValueFunctionCache {
 public:
  // `bounded_margin` as PlannerParams::bounded_margin
  ValueFunctionCache(std::size_t budget_bytes, double bounded_margin);

  // The value function of the goal cell `key` that serves a robot at `from` (nullptr: one that
  // serves every start), from the cache or among those still held elsewhere: a hit. nullptr when
  // there is none: a miss, to compute (outside the cache, so that other goals are served
  // meanwhile) and insert.
  std::shared_ptr<const ValueFunction> find(std::size_t key, const Eigen::Vector2d* from);
  // `computed` for the same request, counted while alive and cached; unless another thread was
  // faster with one that covers as much, which is then returned instead.
  std::shared_ptr<const ValueFunction> insert(std::size_t key, const Eigen::Vector2d* from,
                                              std::unique_ptr<ValueFunction> computed);

  ValueIterationPlanner::CacheStats stats() const;

 private:
  // what a value function must cover: everything, or `from` with room to spare
  bool covers(const ValueFunction& vf, const Eigen::Vector2d* from) const;
  // drops the least recently used until what is alive fits the budget, the newest staying (those
  // still held elsewhere stay alive, and can be handed out again, until their holders let go);
  // with the mutex held
  void fit_budget();

  const std::size_t budget_;
  const double bounded_margin_;
  mutable std::mutex mutex_;
  LruCache<std::size_t, std::shared_ptr<const ValueFunction>> lru_;  // by goal cell; cost: bytes
  // every value function handed out, by goal cell, while anyone holds it
  std::unordered_map<std::size_t, std::weak_ptr<const ValueFunction>> handed_out_;
  // the count and size of those alive, kept by their deleters (shared: a value function may
  // outlive the cache only in a caller's bug, but its deleter must not dangle)
  struct Alive {
    std::atomic<std::size_t> count{0}, bytes{0};
  };
  std::shared_ptr<Alive> alive_ = std::make_shared<Alive>();
  std::size_t hits_ = 0;
  std::size_t misses_ = 0;
};

}  // namespace pss
