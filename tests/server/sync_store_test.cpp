// The robots' sync logs: appending, rotation within the size limit, reading the newest back and
// slices found by bisection, with torn lines passed over.
#include "pss/server/sync_store.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pss/predictor/rng.hpp"
#include "pss/server/service_error.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using test::stamps_of;

SyncMessage message(double stamp) {
  SyncMessage m;
  m.robot = "r";
  m.stamp = stamp;
  m.pose = {1.0, 2.0, 0.5};
  m.v = 0.25;
  return m;
}

std::string line(double stamp) {
  return to_json(message(stamp)).dump();
}

// the whole slice read back, in pieces of `piece` bytes as a server sends it
std::string read_all(const SyncSlice& s, std::size_t piece = 7) {
  std::string out;
  for (std::uint64_t at = 0; at < s.size(); at += piece)
    EXPECT_TRUE(
        s.read(at, static_cast<std::size_t>(std::min<std::uint64_t>(piece, s.size() - at)), out));
  return out;
}

std::vector<double> stamps_of(const SyncSlice& s) {
  std::istringstream in(read_all(s));
  return stamps_of(read_sync_log(in, "slice"));
}

class SyncStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::output_dir() / "sync_store" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
  }
  std::filesystem::path dir_;
};

TEST_F(SyncStoreTest, RotationKeepsTheLogWithinItsLimitAndTheNewestSyncs) {
  const std::size_t one = line(1000.0).size() + 1;
  const SyncStore store(dir_, 20 * one);  // two segments of at most 10 lines
  for (int i = 0; i < 95; ++i) store.append("r", line(1000.0 + i));
  const auto size = [](const std::filesystem::path& p) {
    return std::filesystem::exists(p) ? std::filesystem::file_size(p) : 0;
  };
  EXPECT_LE(size(store.current("r")) + size(store.previous("r")), 20 * one);
  EXPECT_GT(size(store.previous("r")), 0u);
  // the newest are there, in order, across both segments
  const auto tail = store.tail("r", 15);
  ASSERT_EQ(tail.size(), 15u);
  for (int i = 0; i < 15; ++i) EXPECT_EQ(tail[static_cast<std::size_t>(i)].stamp, 1080.0 + i);
  // more than the log holds: what it holds (the 15 newest fill both segments of this size)
  EXPECT_EQ(store.tail("r", 1000).size(), 15u);
  EXPECT_EQ(store.tail("r", 1).back().stamp, 1094.0);
  EXPECT_EQ(store.robots(), std::vector<std::string>{"r"});
}

TEST_F(SyncStoreTest, AnOversizedLineIsStillKept) {
  const SyncStore store(dir_, 10);  // smaller than any line: the newest is kept all the same
  store.append("r", line(1.0));
  store.append("r", line(2.0));
  store.append("r", line(3.0));
  EXPECT_EQ(stamps_of(store.tail("r", 5)), (std::vector<double>{2.0, 3.0}));
}

TEST_F(SyncStoreTest, TornLinesArePassedOver) {
  const SyncStore store(dir_, 1 << 20);
  store.append("r", line(1.0));
  {
    // a power cut in the middle of a line, then the next sync
    std::ofstream out(store.current("r"), std::ios::app);
    out << line(2.0).substr(0, 30);
  }
  store.append("r", line(3.0));
  store.append("r", line(4.0));
  EXPECT_EQ(stamps_of(store.tail("r", 10)), (std::vector<double>{1.0, 3.0, 4.0}));
  const auto all = store.slice("r", std::nullopt, std::nullopt, 100);
  EXPECT_EQ(stamps_of(*all), (std::vector<double>{1.0, 3.0, 4.0}));
  // a last line still being written is not read
  {
    std::ofstream out(store.current("r"), std::ios::app);
    out << line(5.0);  // no newline yet
  }
  EXPECT_EQ(store.tail("r", 1).back().stamp, 4.0);
  EXPECT_EQ(stamps_of(*store.slice("r", 3.5, std::nullopt, 100)), std::vector<double>{4.0});
}

TEST_F(SyncStoreTest, SlicesAreFoundByBisectionAndCutAtTheLimit) {
  // a log of a few MiB, so that bisection has many steps; random gaps between the stamps
  const SyncStore store(dir_, 64ull << 20);
  Rng rng(7);
  std::vector<double> stamps;
  double t = 1.7e9;
  for (int i = 0; i < 20000; ++i) {
    t += rng.uniform(0.01, 2.0);
    stamps.push_back(t);
    store.append("r", line(t));
  }
  // against the plain filter, for random ranges and limits
  for (int k = 0; k < 40; ++k) {
    const double from = stamps.front() + rng.uniform(-10.0, stamps.back() - stamps.front());
    const double to = from + rng.uniform(0.0, 2000.0);
    const std::size_t limit = 1 + static_cast<std::size_t>(rng.uniform(0.0, 700.0));
    std::vector<double> expected;
    std::optional<double> next;
    for (double s : stamps) {
      if (s < from || s > to) continue;
      if (expected.size() == limit) {
        next = s;
        break;
      }
      expected.push_back(s);
    }
    const auto slice = store.slice("r", from, to, limit);
    EXPECT_EQ(stamps_of(*slice), expected) << "from " << from << " to " << to;
    EXPECT_EQ(slice->count(), expected.size());
    EXPECT_EQ(slice->next_from(), next);
  }
  // going on from X-PSS-Next-From gives the rest, nothing twice
  std::vector<double> paged;
  std::optional<double> from;
  for (;;) {
    const auto page = store.slice("r", from, std::nullopt, 3000);
    const auto got = stamps_of(*page);
    paged.insert(paged.end(), got.begin(), got.end());
    if (!page->next_from()) break;
    from = page->next_from();
  }
  EXPECT_EQ(paged, stamps);
}

TEST_F(SyncStoreTest, AnUnwritableLogAnswers503) {
  std::filesystem::create_directories(dir_);
  const SyncStore store(dir_, 1 << 20);
  std::filesystem::create_directories(store.current("r"));  // a folder where the file goes
  try {
    store.append("r", line(1.0));
    FAIL() << "appended to a folder";
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.status(), 503);
  }
}

}  // namespace
}  // namespace pss
