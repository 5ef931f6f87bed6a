// StreamHub without GL or HTTP: streams of one channel share one render per tick, streams are
// paced at their rate, a slow stream skips ticks instead of queueing them, max_streams, a
// failing render, a robot that is gone and stop().
#include "pss/server/stream_hub.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "pss/server/service.hpp"

namespace pss {
namespace {

using Clock = std::chrono::steady_clock;

// a renderer that counts its calls and takes `cost` seconds
StreamRenderer counting(std::atomic<int>& calls, double cost = 0.0) {
  return [&calls, cost] {
    ++calls;
    if (cost > 0) std::this_thread::sleep_for(std::chrono::duration<double>(cost));
    auto bytes = std::make_shared<FrameBytes>(1, std::uint8_t{42});
    return StreamFrame{bytes, 0.0, 0};
  };
}

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

TEST(StreamHub, StreamsOfOneChannelShareOneRenderPerTick) {
  StreamHub hub;
  std::atomic<int> calls{0};
  constexpr int kStreams = 8, kFrames = 10;
  std::vector<std::thread> viewers;
  std::atomic<int> frames{0};
  for (int i = 0; i < kStreams; ++i) {
    viewers.emplace_back([&] {
      auto s = hub.open("robot|corridor", 20.0, counting(calls));
      for (int k = 0; k < kFrames; ++k)
        if (s->next()) ++frames;
    });
  }
  for (auto& v : viewers) v.join();
  EXPECT_EQ(frames.load(), kStreams * kFrames);
  // 10 ticks of 8 viewers: 10 renders when all meet on the grid; streams that open a few ms
  // apart may each render their first frame, and a viewer that reaches a tick only after the
  // others moved on (thread start-up on a loaded machine) renders that one itself. Far fewer
  // than one per viewer and frame (80) all the same.
  EXPECT_GE(calls.load(), kFrames);
  EXPECT_LE(calls.load(), kFrames + kStreams + 4);
  EXPECT_EQ(hub.active(), 0u);
  EXPECT_EQ(hub.channels(), 0u);
  EXPECT_EQ(hub.counters().delivered, static_cast<std::uint64_t>(kStreams * kFrames));
}

TEST(StreamHub, DifferentChannelsRenderApart) {
  StreamHub hub;
  std::atomic<int> a{0}, b{0};
  auto s1 = hub.open("robot-a", 20.0, counting(a));
  auto s2 = hub.open("robot-b", 20.0, counting(b));
  EXPECT_EQ(hub.channels(), 2u);
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(s1->next());
    ASSERT_TRUE(s2->next());
  }
  EXPECT_EQ(a.load(), 3);
  EXPECT_EQ(b.load(), 3);
}

TEST(StreamHub, PacesFramesAtTheStreamRate) {
  StreamHub hub;
  std::atomic<int> calls{0};
  auto s = hub.open("r", 10.0, counting(calls));
  const auto begin = Clock::now();
  ASSERT_TRUE(s->next());  // the first frame at once
  EXPECT_LT(since(begin), 0.05);
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(s->next());
  // 10 more ticks of 100 ms: between 0.9 s (the first tick of the grid comes up to one period
  // after the first frame) and 1.0 s, plus scheduling slack on a loaded 2-core machine
  EXPECT_GE(since(begin), 0.9);
  EXPECT_LT(since(begin), 1.3);
  EXPECT_EQ(calls.load(), 11);
}

TEST(StreamHub, ASlowerStreamTakesFramesOfAFasterOne) {
  StreamHub hub;
  std::atomic<int> calls{0};
  std::atomic<bool> done{false};
  std::thread fast([&] {
    auto s = hub.open("r", 20.0, counting(calls));
    while (!done) s->next();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(120));
  {
    auto slow = hub.open("r", 5.0, counting(calls));
    for (int k = 0; k < 5; ++k) ASSERT_TRUE(slow->next());
  }
  done = true;
  fast.join();
  // ~1 s at 20 fps: about 20 renders for both; the slow stream's ticks (every 4th of the grid)
  // are the fast one's, so at most its first frame is rendered for it alone
  const auto c = hub.counters();
  EXPECT_LE(c.rendered, c.delivered - 4);
}

TEST(StreamHub, ASlowViewerSkipsTicksInsteadOfQueueingThem) {
  StreamHub hub;
  std::atomic<int> calls{0};
  auto s = hub.open("r", 20.0, counting(calls));
  ASSERT_TRUE(s->next());
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // a client that reads slowly
  const auto begin = Clock::now();
  ASSERT_TRUE(s->next());
  // the next tick comes within one period (50 ms; slack for the loaded machine), not the ten
  // missed ones one after another
  EXPECT_LT(since(begin), 0.1);
  EXPECT_GE(hub.counters().skipped, 8u);
}

TEST(StreamHub, MaxStreamsAnswers503AndFreesSlotsOnClose) {
  StreamHub hub(StreamHubOptions{2, 30.0});
  std::atomic<int> calls{0};
  auto a = hub.open("r", 10.0, counting(calls));
  auto b = hub.open("s", 10.0, counting(calls));
  try {
    hub.open("r", 10.0, counting(calls));
    FAIL() << "a third stream opened";
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.status(), 503);
    EXPECT_STREQ(e.what(), "too many streams: 2 are open (--max-streams 2); retry later");
  }
  EXPECT_EQ(hub.counters().refused, 1u);
  b.reset();
  EXPECT_NO_THROW(hub.open("r", 10.0, counting(calls)));
}

TEST(StreamHub, BadRatesAre400) {
  StreamHub hub;
  std::atomic<int> calls{0};
  for (double fps : {0.0, -1.0, 31.0, std::nan("")}) {
    try {
      hub.open("r", fps, counting(calls));
      FAIL() << fps;
    } catch (const ServiceError& e) {
      EXPECT_EQ(e.status(), 400);
      EXPECT_EQ(std::string(e.what()).rfind("fps: expected a rate above 0 and at most 30", 0), 0u)
          << e.what();
    }
  }
  EXPECT_EQ(hub.active(), 0u);
}

TEST(StreamHub, AFailedRenderSkipsTheTickAndAGoneRobotEndsTheStream) {
  StreamHub hub;
  int calls = 0;
  auto s = hub.open("r", 20.0, [&calls]() -> StreamFrame {
    ++calls;
    if (calls == 2) throw ServiceError(503, "the render queue is full");
    if (calls == 4) throw ServiceError(404, "no robot 'r'");
    return StreamFrame{std::make_shared<FrameBytes>(1, std::uint8_t{1}), 0.0, 0};
  });
  const auto first = s->next();
  ASSERT_TRUE(first);
  const auto second = s->next();  // the failed tick is skipped: this is the third render
  ASSERT_TRUE(second);
  EXPECT_EQ(second->seq, first->seq + 1);
  EXPECT_EQ(calls, 3);
  EXPECT_FALSE(s->next());  // 404: the robot is gone
  EXPECT_EQ(hub.counters().failed, 2u);
}

TEST(StreamHub, StopEndsWaitingStreams) {
  StreamHub hub;
  std::atomic<int> calls{0};
  auto s = hub.open("r", 0.2, counting(calls));  // a tick every 5 s
  ASSERT_TRUE(s->next());
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    hub.stop();
  });
  // the grid's next tick may fall within those 100 ms (one at most: they are 5 s apart), then
  // the stream waits for the one after and stop() wakes it
  const auto begin = Clock::now();
  int frames = 0;
  while (s->next()) ++frames;
  EXPECT_LE(frames, 1);
  EXPECT_LT(since(begin), 1.0);  // woken by stop(), not a 5 s tick
  stopper.join();
  try {
    hub.open("r", 10.0, counting(calls));
    FAIL();
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.status(), 503);
  }
}

}  // namespace
}  // namespace pss
