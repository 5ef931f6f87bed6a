// frame.png through the render pool, in-process on loopback: PNG frames, the ETag and 304, the
// frame cache, identical requests sharing one render, and 503 + Retry-After when the queue is
// full; Cache-Control: frames with an explicit t cacheable for --frame-max-age, frames of "now"
// not. OSMesa (or $PSS_GL).
#include <atomic>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "gtest/gtest.h"
#include "office_fixture.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"
#include "pss/renderer/gl_context.hpp"
#include "pss/server/http_server.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/render_pool.hpp"
#include "pss/server/service.hpp"
#include "server/serve_process.hpp"

// after Eigen (see http_server.cpp)
#include <httplib.h>

namespace pss {
namespace {

class RenderServerTest : public test::OfficeTest {
 protected:
  void start(std::size_t queue_capacity = 32, int threads = 1, HttpOptions http = {}) {
    ServiceOptions options;
    options.clock = [] { return 100.0; };
    service_ = std::make_unique<Service>(*world_, *planner_, options, metrics_);
    RenderPoolOptions render;
    render.threads = threads;
    render.queue_capacity = queue_capacity;
    render.backend = gl_backend_from_env(GlBackend::osmesa);
    render.cache_mib = 8.0;
    pool_ = std::make_unique<RenderPool>(*world_, render, metrics_);
    http_ = std::make_unique<HttpServer>(*service_, metrics_, pool_.get(), http);
    port_ = http_->bind("127.0.0.1", 0);
    http_->start();
    httplib::Client c("127.0.0.1", port_);
    const std::string body =
        R"({"stamp": 99.0, "pose": {"x": 3.0, "y": 0.0, "theta": 0.0}, )"
        R"("velocity": {"v": 0.5, "omega": 0.2}, "goal": {"x": 12.0, "y": 0.0}})";
    ASSERT_EQ(c.Post("/api/v1/robots/r/sync", body, "application/json")->status, 200);
  }
  void TearDown() override {
    if (http_) http_->stop();
    http_.reset();
    pool_.reset();
    service_.reset();
  }
  httplib::Result get(const std::string& path, const httplib::Headers& headers = {}) const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(120, 0);
    return c.Get(path.c_str(), headers);
  }

  Metrics metrics_;
  std::unique_ptr<Service> service_;
  std::unique_ptr<RenderPool> pool_;
  std::unique_ptr<HttpServer> http_;
  int port_ = 0;
};

bool is_png(const std::string& body) {
  return body.size() > 8 && body.substr(1, 3) == "PNG";
}

TEST_F(RenderServerTest, FramesCarryAnETagAndAreCached) {
  start();
  const std::string path = "/api/v1/robots/r/frame.png?t=101&width=160&height=120&camera=top";
  auto first = get(path);
  ASSERT_TRUE(first);
  ASSERT_EQ(first->status, 200) << first->body;
  EXPECT_EQ(first->get_header_value("Content-Type"), "image/png");
  EXPECT_TRUE(is_png(first->body));
  const std::string etag = first->get_header_value("ETag");
  ASSERT_FALSE(etag.empty());

  // 101.01 s quantises to the same 50 ms frame: same ETag, served from the cache
  auto second = get("/api/v1/robots/r/frame.png?t=101.01&width=160&height=120&camera=top");
  EXPECT_EQ(second->get_header_value("ETag"), etag);
  EXPECT_EQ(second->body, first->body);
  auto not_modified = get(path, {{"If-None-Match", etag}});
  EXPECT_EQ(not_modified->status, 304);
  EXPECT_TRUE(not_modified->body.empty());
  EXPECT_EQ(pool_->cache().entries(), 1u);

  // another predictor or time is another frame
  auto both =
      get("/api/v1/robots/r/frame.png?t=101&width=160&height=120&camera=top&predictor=both");
  ASSERT_EQ(both->status, 200);
  EXPECT_NE(both->get_header_value("ETag"), etag);
  EXPECT_NE(both->body, first->body);  // the extrapolation ghost is drawn too
  const std::string text = metrics_.prometheus();
  EXPECT_NE(text.find("pss_frame_cache_total{result=\"hit\"} 1"), std::string::npos) << text;
  EXPECT_NE(text.find("pss_frame_seconds_count 2"), std::string::npos);
}

// an explicit t is one picture until the robot's next sync: shared caches may keep it for
// frame_max_age seconds (`--frame-max-age`, default 1); "now" moves on with the clock: no-cache
// (still with an ETag, so a client may revalidate it)
TEST_F(RenderServerTest, FramesWithATAreCacheableAndFramesOfNowAreNot) {
  start();
  for (const std::string format : {"png", "jpg"}) {
    const std::string base = "/api/v1/robots/r/frame." + format + "?width=160&height=120";
    auto at_t = get(base + "&t=101");
    ASSERT_TRUE(at_t);
    ASSERT_EQ(at_t->status, 200) << at_t->body;
    EXPECT_EQ(at_t->get_header_value("Cache-Control"), "public, max-age=1") << format;
    EXPECT_FALSE(at_t->get_header_value("ETag").empty()) << format;
    auto now = get(base);
    ASSERT_TRUE(now);
    ASSERT_EQ(now->status, 200) << now->body;
    EXPECT_EQ(now->get_header_value("Cache-Control"), "no-cache") << format;
    EXPECT_FALSE(now->get_header_value("ETag").empty()) << format;
    // a 304 of either says the same
    auto again = get(base + "&t=101", {{"If-None-Match", at_t->get_header_value("ETag")}});
    ASSERT_TRUE(again);
    EXPECT_EQ(again->status, 304);
    EXPECT_EQ(again->get_header_value("Cache-Control"), "public, max-age=1") << format;
  }
}

TEST_F(RenderServerTest, FrameMaxAgeSetsTheCacheTimeAndZeroMakesEveryFrameNoCache) {
  for (const int max_age : {5, 0}) {
    HttpOptions http;
    http.frame_max_age = max_age;
    start(32, 1, http);
    auto at_t = get("/api/v1/robots/r/frame.png?width=160&height=120&t=101");
    ASSERT_TRUE(at_t);
    ASSERT_EQ(at_t->status, 200) << at_t->body;
    EXPECT_EQ(at_t->get_header_value("Cache-Control"),
              max_age > 0 ? "public, max-age=" + std::to_string(max_age) : "no-cache");
    TearDown();  // (the next start binds a server of its own)
  }
}

TEST_F(RenderServerTest, AFullQueueAnswers503WithRetryAfter) {
  start(/*queue_capacity=*/1, /*threads=*/1);
  constexpr int kClients = 8;
  std::atomic<int> ok{0}, busy{0}, other{0}, retry_after{0};
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&, i] {
      auto r = get("/api/v1/robots/r/frame.png?width=640&height=480&t=" + std::to_string(100 + i));
      if (r && r->status == 200 && is_png(r->body)) {
        ++ok;
      } else if (r && r->status == 503) {
        ++busy;
        if (r->get_header_value("Retry-After") == "1") ++retry_after;
        EXPECT_TRUE(nlohmann::json::parse(r->body).contains("error"));
      } else {
        ++other;
      }
    });
  }
  for (auto& c : clients) c.join();
  EXPECT_EQ(other.load(), 0);
  EXPECT_GE(ok.load(), 1);
  EXPECT_GE(busy.load(), 1);  // 8 distinct frames at once, one worker, one queue slot
  EXPECT_EQ(retry_after.load(), busy.load());
  auto after = get("/api/v1/robots/r/frame.png?width=64&height=48");
  EXPECT_EQ(after->status, 200);  // and it recovers
}

// One client flooding the render queue with distinct frames does not lock another out: the
// queue is shared in turns across client addresses (127.0.0.2 is this machine too).
TEST_F(RenderServerTest, TheRenderQueueIsFairAcrossClients) {
  start(/*queue_capacity=*/8, /*threads=*/1);
  std::atomic<bool> stop{false};
  std::atomic<int> greedy_ok{0}, greedy_busy{0};
  std::vector<std::thread> greedy;
  for (int g = 0; g < 12; ++g) {
    greedy.emplace_back([&, g] {
      for (int k = 0; !stop; ++k) {
        test::RawClient c(port_, "127.0.0.2");
        c.send(test::get_request("/api/v1/robots/r/frame.png?width=320&height=240&t=" +
                                 std::to_string(100.0 + 0.05 * (g + 12 * k))));
        const int status = c.read_reply(60.0).status;
        ++(status == 200 ? greedy_ok : greedy_busy);
      }
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the flood is on
  int polite_ok = 0;
  for (int k = 0; k < 10; ++k) {
    test::RawClient c(port_, "127.0.0.1");
    c.send(test::get_request("/api/v1/robots/r/frame.png?width=320&height=240&t=" +
                             std::to_string(200.0 + 0.05 * k)));
    polite_ok += c.read_reply(60.0).status == 200 ? 1 : 0;
  }
  stop = true;
  for (auto& t : greedy) t.join();
  EXPECT_EQ(polite_ok, 10);          // every polite request was drawn
  EXPECT_GT(greedy_busy.load(), 0);  // while the flood was turned away beyond its share
  EXPECT_GT(greedy_ok.load(), 0);    // and still served in its turn
}

TEST(FrameCache, EvictsTheLeastRecentlyUsedWithinItsBytes) {
  FrameCache cache(100);
  const auto png = [](std::size_t n) { return std::make_shared<const FrameBytes>(n, 0); };
  cache.put("a", png(40));
  cache.put("b", png(40));
  ASSERT_NE(cache.get("a"), nullptr);  // a is now the most recent
  cache.put("c", png(40));             // 3 x (40 + 1) > 100: b goes
  EXPECT_EQ(cache.get("b"), nullptr);
  EXPECT_NE(cache.get("a"), nullptr);
  EXPECT_NE(cache.get("c"), nullptr);
  EXPECT_LE(cache.bytes(), 100u);
  cache.put("huge", png(1000));  // larger than the whole cache: not kept
  EXPECT_EQ(cache.get("huge"), nullptr);
}

}  // namespace
}  // namespace pss
