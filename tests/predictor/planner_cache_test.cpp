// The planner's value-function cache: its budget counts every value function alive, cached or
// only held by a caller, and one still held is handed out again instead of computed twice.
#include <gtest/gtest.h>
#include <malloc.h>

#include <memory>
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
