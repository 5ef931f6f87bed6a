// The planner's value-function cache: its budget counts every value function alive, cached or
// only held by a caller, and one still held is handed out again instead of computed twice.
#include "pss/predictor/planner_cache.hpp"

#include <gtest/gtest.h>
#include <malloc.h>

#include <memory>
#include <thread>
#include <vector>

#include "pss/predictor/lru_cache.hpp"
#include "pss/predictor/planner.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

TEST(LruCacheTest, DropsTheLeastRecentlyUsedToFitTheBudget) {
  LruCache<int, std::string> cache;
  cache.put(1, "a", 10);
  cache.put(2, "b", 20);
  cache.put(3, "c", 30);
  ASSERT_NE(cache.get(1), nullptr);  // 1 is the most recent now: 2 is the oldest
  cache.shrink_to(45);
  EXPECT_EQ(cache.get(2), nullptr);
  EXPECT_EQ(cache.cost(), 40u);
  cache.put(1, "A", 5);  // replacing updates the cost
  EXPECT_EQ(*cache.get(1), "A");
  EXPECT_EQ(cache.cost(), 35u);
  const auto oldest = cache.pop_oldest();
  ASSERT_TRUE(oldest.has_value());
  EXPECT_EQ(oldest->key, 3);
  EXPECT_TRUE(cache.erase(1));
  EXPECT_FALSE(cache.erase(1));
  EXPECT_TRUE(cache.empty());
  EXPECT_EQ(cache.cost(), 0u);
}

using Eigen::Vector2d;

// The cache alone, fed copies of what a planner computes for the goal (5, 2) of a 40 m hall
// (bounded margin 3 m).
class ValueFunctionCacheTest : public ::testing::Test {
 protected:
  static constexpr std::size_t kBudget = std::size_t{1} << 30;
  void SetUp() override {
    world_ = test::box_room(40.0f, 4.0f);
    PlannerParams params;
    params.bounded_margin = 3.0;
    planner_ = std::make_unique<ValueIterationPlanner>(*world_, params);
  }
  // complete, or bounded for a robot at `from`
  std::unique_ptr<ValueFunction> computed(const Vector2d* from = nullptr) const {
    const Vector2d goal(5.0, 2.0);
    const auto vf = from != nullptr ? planner_->compute_value_function(goal, *from)
                                    : planner_->compute_value_function(goal);
    return std::make_unique<ValueFunction>(*vf);
  }
  std::unique_ptr<World> world_;
  std::unique_ptr<ValueIterationPlanner> planner_;
};

TEST_F(ValueFunctionCacheTest, AMissIsComputedAndInsertedThenHits) {
  ValueFunctionCache cache(kBudget, 3.0);
  EXPECT_EQ(cache.find(7, nullptr), nullptr);
  const auto vf = cache.insert(7, nullptr, computed());
  EXPECT_EQ(cache.find(7, nullptr), vf);
  EXPECT_EQ(cache.find(8, nullptr), nullptr);  // another goal cell
  const auto stats = cache.stats();
  EXPECT_EQ(stats.hits, 1u);
  EXPECT_EQ(stats.misses, 2u);
  EXPECT_EQ(stats.entries, 1u);
  EXPECT_EQ(stats.bytes, vf->bytes());
  EXPECT_EQ(stats.alive, 1u);
  EXPECT_EQ(stats.alive_bytes, vf->bytes());
}

TEST_F(ValueFunctionCacheTest, ABoundedOneServesTheStartsItCoversWithRoomToSpare) {
  ValueFunctionCache cache(kBudget, 3.0);
  const Vector2d near(3.0, 2.0), nearer(3.5, 2.0), far(30.0, 2.0);
  const auto bounded = cache.insert(1, &near, computed(&near));
  ASSERT_FALSE(bounded->complete());
  // its bound is V(near) + 3 m = 5 m: a start of value 1.5 m is covered with 1.5 m to spare
  EXPECT_EQ(cache.find(1, &nearer), bounded);
  EXPECT_EQ(cache.find(1, &far), nullptr);
  EXPECT_EQ(cache.find(1, nullptr), nullptr);  // serving every start needs a complete one
}

TEST_F(ValueFunctionCacheTest, AnInsertKeepsTheOneAnotherThreadWasFasterWith) {
  // two requests missed the same goal cell and both computed: the later insert hands out the
  // one already cached when it covers as much
  ValueFunctionCache cache(kBudget, 3.0);
  const auto first = cache.insert(1, nullptr, computed());
  EXPECT_EQ(cache.insert(1, nullptr, computed()), first);
  // a larger bounded one replaces a smaller one, not the other way round
  const Vector2d near(3.0, 2.0), far(30.0, 2.0);
  const auto small = cache.insert(2, &near, computed(&near));
  const auto large = cache.insert(2, &far, computed(&far));
  EXPECT_NE(large, small);
  EXPECT_EQ(cache.insert(2, &near, computed(&near)), large);
  const auto stats = cache.stats();
  EXPECT_EQ(stats.entries, 2u);
  EXPECT_EQ(stats.alive, 3u);  // first, large and small (held here): the duplicates went at once
}

class PlannerCacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = test::box_room(6.0f, 4.0f);
    one_ = ValueIterationPlanner(*world_).compute_value_function({1.0, 1.0})->bytes();
  }
  // a planner whose budget holds `n` value functions of the room
  std::unique_ptr<ValueIterationPlanner> planner(double n) const {
    PlannerParams params;
    params.cache_budget_mib = n * static_cast<double>(one_) / (1024.0 * 1024.0);
    return std::make_unique<ValueIterationPlanner>(*world_, params);
  }
  std::unique_ptr<World> world_;
  std::size_t one_ = 0;
};

TEST_F(PlannerCacheTest, ValueFunctionsHeldElsewhereCountAgainstTheBudget) {
  const auto p = planner(2.5);
  // three held by callers (as live predictors hold theirs): all alive, so the cache keeps only
  // the newest of them
  std::vector<std::shared_ptr<const ValueFunction>> held;
  for (const double x : {1.0, 2.0, 3.0}) held.push_back(p->value_function({x, 1.0}));
  auto stats = p->cache_stats();
  EXPECT_EQ(stats.alive, 3u);
  EXPECT_EQ(stats.alive_bytes, 3 * one_);
  EXPECT_EQ(stats.entries, 1u);
  // let go of them: only the cached one stays alive
  held.clear();
  stats = p->cache_stats();
  EXPECT_EQ(stats.alive, 1u);
  EXPECT_EQ(stats.alive_bytes, one_);
  // with nobody holding any, the budget holds two
  for (const double x : {1.0, 2.0, 3.0, 4.0}) p->value_function({x, 1.0});
  stats = p->cache_stats();
  EXPECT_EQ(stats.entries, 2u);
  EXPECT_EQ(stats.alive_bytes, 2 * one_);
}

TEST_F(PlannerCacheTest, AValueFunctionStillHeldIsHandedOutAgain) {
  const auto p = planner(1.0);
  auto a = p->value_function({1.0, 1.0});
  p->value_function({2.0, 1.0});  // evicts a from the cache; the caller still holds it
  const auto before = p->cache_stats();
  EXPECT_EQ(p->value_function({1.0, 1.0}), a);  // the same one, not computed again
  const auto after = p->cache_stats();
  EXPECT_EQ(after.hits, before.hits + 1);
  EXPECT_EQ(after.misses, before.misses);
  // once nobody holds it, it is gone and computed anew
  const std::weak_ptr<const ValueFunction> weak = a;
  const auto b = p->value_function({3.0, 1.0});  // evicts a again
  a.reset();
  EXPECT_TRUE(weak.expired());
  const auto misses = p->cache_stats().misses;
  p->value_function({1.0, 1.0});
  EXPECT_EQ(p->cache_stats().misses, misses + 1);
}

TEST_F(PlannerCacheTest, EvictsTheLeastRecentlyUsed) {
  const auto p = planner(2.5);
  const OccupancyGrid& g = p->inflated_grid();
  const Vector2d a_goal = g.center_of(g.cell_of({1.0, 1.0}));
  const auto a = p->value_function(a_goal);
  EXPECT_EQ(p->value_function(a_goal + Vector2d(0.01, 0.01)), a);  // same cell: the cached one
  p->value_function({2.0, 1.0});                                   // b
  p->value_function(a_goal);                                       // a is the most recent now
  p->value_function({3.0, 1.0});                                   // c evicts b
  auto stats = p->cache_stats();
  EXPECT_EQ(stats.entries, 2u);
  EXPECT_EQ(stats.bytes, 2 * one_);
  EXPECT_EQ(stats.hits, 2u);
  EXPECT_EQ(stats.misses, 3u);
  EXPECT_EQ(p->value_function(a_goal), a);  // still there
  p->value_function({2.0, 1.0});            // b was evicted: computed again
  stats = p->cache_stats();
  EXPECT_EQ(stats.hits, 3u);
  EXPECT_EQ(stats.misses, 4u);
  // a zero budget still keeps the newest
  const auto tiny = planner(0.0);
  tiny->value_function({1.0, 1.0});
  tiny->value_function({2.0, 1.0});
  EXPECT_EQ(tiny->cache_stats().entries, 1u);
}

TEST(PlannerCache, BoundedValueFunctionsGrowWhenAStartNeedsMore) {
  const auto world = test::box_room(40.0f, 4.0f);
  PlannerParams params;
  params.bounded_margin = 3.0;
  const ValueIterationPlanner planner(*world, params);
  const Vector2d goal(5.0, 2.0);
  const auto near = planner.value_function(goal, {3.0, 2.0});
  EXPECT_EQ(planner.value_function(goal, {3.5, 2.0}), near);   // covered: the cached one
  const auto far = planner.value_function(goal, {30.0, 2.0});  // not covered: a larger one
  EXPECT_NE(far, near);
  EXPECT_GT(far->bound(), near->bound());
  EXPECT_EQ(planner.value_function(goal, {3.0, 2.0}), far);  // the larger one serves both
  EXPECT_EQ(planner.cache_stats().entries, 1u);
  // a request without a start needs the complete one
  EXPECT_TRUE(planner.value_function(goal)->complete());
  // an unreachable start makes the computation run to completion
  EXPECT_TRUE(planner.compute_value_function(goal, {-5.0, 2.0})->complete());
}

TEST(PlannerCache, ConcurrentRequestsShareValueFunctions) {
  const auto world = test::box_room(8.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  const std::vector<Vector2d> goals = {{1.0, 1.0}, {7.0, 3.0}, {2.0, 3.0}, {6.0, 1.0}, {5.0, 2.0}};
  constexpr int kThreads = 4, kRequests = 20;
  std::vector<std::vector<double>> seen(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kRequests; ++i) {
        const auto vf = planner.value_function(goals[(i * (t + 1)) % goals.size()]);
        seen[t].push_back(vf->value_at({1.5, 2.0}));
      }
    });
  }
  for (auto& th : threads) th.join();
  const auto stats = planner.cache_stats();
  EXPECT_EQ(stats.hits + stats.misses, std::size_t{kThreads * kRequests});
  EXPECT_EQ(stats.entries, goals.size());
  // every thread saw the values a single thread computes
  for (int t = 0; t < kThreads; ++t)
    for (int i = 0; i < kRequests; ++i)
      EXPECT_EQ(seen[t][i], planner.compute_value_function(goals[(i * (t + 1)) % goals.size()])
                                ->value_at({1.5, 2.0}));
}

// the bytes the process's heap holds for its callers (glibc: allocated chunks and mappings)
std::size_t heap_in_use() {
  const struct mallinfo2 info = mallinfo2();
  return info.uordblks + info.hblkhd;
}

TEST_F(PlannerCacheTest, AValueFunctionNobodyHoldsIsFreedAtOnce) {
  // the cache remembers those it handed out (weakly) to hand them out again while held; that
  // memory must not keep one alive once its last holder lets go
  const auto p = planner(1.0);
  p->value_function({0.5, 1.0});
  const std::size_t before = heap_in_use();
  for (int k = 1; k <= 40; ++k) p->value_function({0.5 + 0.1 * k, 1.0});  // each dropped at once
  const std::size_t after = heap_in_use();
  EXPECT_EQ(p->cache_stats().alive, 1u);  // the cached newest
  // the newest replaced the first in the cache: what grows is the cache's bookkeeping (tens of
  // bytes per goal), far from the 40 value functions' 40 * one_ bytes that kept ones would hold
  EXPECT_LT(after, before + 4 * one_) << "one value function: " << one_ << " bytes";
}

}  // namespace
}  // namespace pss
