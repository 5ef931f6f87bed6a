// `pss serve` under hostile and heavy use, as a separate process: the bind rule, slow clients,
// the connection limit, descriptors and memory that do not grow with robots, and crash safety
// (SIGKILL at random moments, then a restart on the same data directory).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "pss/predictor/rng.hpp"
#include "pss/predictor/sync_message.hpp"
#include "server/run_process.hpp"
#include "server/serve_process.hpp"
#include "test_util.hpp"

// after Eigen (see http_server.cpp)
#include <httplib.h>

namespace pss {
namespace {

using Clock = std::chrono::steady_clock;

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// a sync of a robot at (x, 0) heading for (gx, 0); without a goal (gx < 0) PSS keeps sensing
// and deciding for as long as it is rolled out, so an hour ahead costs seconds
std::string sync_to_goal(double stamp, double x, double gx = 20.0) {
  std::ostringstream s;
  s.precision(17);
  s << R"({"stamp": )" << stamp << R"(, "pose": {"x": )" << x
    << R"(, "y": 0.0, "theta": 0.0}, "velocity": {"v": 0.4, "omega": 0.0})";
  if (gx >= 0.0) s << R"(, "goal": {"x": )" << gx << R"(, "y": 0.0})";
  s << "}";
  return s.str();
}

std::vector<std::string> office(std::vector<std::string> more = {}) {
  std::vector<std::string> args = {"--world", test::office_manifest().string()};
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = test::output_dir() / "limits" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(ServeLimits, OtherMachinesMayPostSyncsOnlyWithAToken) {
  const std::string world = " --world " + test::office_manifest().string() + " --port 0";
  const auto refused = test::run_pss("serve" + world + " --bind 0.0.0.0");
  EXPECT_NE(refused.code, 0);
  EXPECT_NE(refused.err.find("--sync-token"), std::string::npos) << refused.err;
  EXPECT_EQ(test::line_count(refused.err), 1) << refused.err;
  // with a token, or when anonymous syncs are wanted, it serves
  for (const std::vector<std::string>& extra :
       {std::vector<std::string>{"--bind", "0.0.0.0", "--sync-token", "t0ken"},
        std::vector<std::string>{"--bind", "0.0.0.0", "--allow-anonymous-sync"},
        std::vector<std::string>{"--bind", "127.0.0.2"}}) {
    test::ServeProcess serve(office(extra));
    EXPECT_GT(serve.port(), 0) << extra[1];
  }
}

// the Foxglove options: a rate beyond 30 Hz, no client allowed, or Foxglove options without the
// port are one clear line and a non-zero exit
TEST(ServeLimits, FoxgloveOptionsOutOfRangeAreOneLineErrors) {
  const std::string world = " --world " + test::office_manifest().string() + " --port 0";
  for (const auto& [options, names] : std::vector<std::pair<std::string, std::string>>{
           {" --foxglove-port 0 --foxglove-rate 31", "--foxglove-rate"},
           {" --foxglove-port 0 --foxglove-rate 0", "--foxglove-rate"},
           {" --foxglove-port 0 --max-foxglove-clients 0", "--max-foxglove-clients"},
           {" --foxglove-port 70000", "--foxglove-port"},
           {" --max-foxglove-clients 5", "need --foxglove-port"}}) {
    const auto r = test::run_pss("serve" + world + options);
    EXPECT_NE(r.code, 0) << options;
    EXPECT_NE(r.err.find(names), std::string::npos) << options << ": " << r.err;
    EXPECT_EQ(test::line_count(r.err), 1) << options << ": " << r.err;
  }
}

// 300 connections trickling one header byte every 2 s do not stop /healthz answering another
// client within 1 s, and are closed by the read timeout (10 s by default).
TEST(ServeLimits, SlowClientsDoNotHoldTheServer) {
  test::ServeProcess serve(office());
  ASSERT_GT(serve.port(), 0);
  constexpr int kSlow = 300;
  const std::string request = test::get_request("/healthz");
  std::vector<std::unique_ptr<test::RawClient>> slow;
  const auto start = Clock::now();
  for (int i = 0; i < kSlow; ++i) {
    slow.push_back(std::make_unique<test::RawClient>(serve.port()));
    ASSERT_TRUE(slow.back()->connected());
    slow.back()->send(request.substr(0, 1));
  }

  // one byte every 2 s on each; meanwhile another client asks /healthz, a new connection each time
  std::atomic<bool> stop{false};
  std::thread trickle([&] {
    for (std::size_t k = 1; !stop && k < request.size(); ++k) {
      for (auto& c : slow) c->send(request.substr(k, 1));
      for (int i = 0; i < 20 && !stop; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  std::vector<double> latencies;
  int answered = 0;
  while (std::chrono::duration<double>(Clock::now() - start).count() < 14.0) {
    const auto t0 = Clock::now();
    test::RawClient c(serve.port());
    c.send(request);
    const auto reply = c.read_reply(5.0);
    latencies.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    answered += reply.status == 200 ? 1 : 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  // by now (past the 10 s read timeout plus its 0.1 s sweep) every slow one was closed
  int closed = 0;
  for (auto& c : slow) closed += c->closed_within(0.5) ? 1 : 0;
  stop = true;
  trickle.join();
  const double worst = *std::max_element(latencies.begin(), latencies.end());
  std::printf("slow clients: %zu healthz, worst %.1f ms, p99 %.1f ms; %d of %d slow ones closed\n",
              latencies.size(), 1000 * worst, 1000 * test::quantile(latencies, 0.99), closed,
              kSlow);
  EXPECT_EQ(answered, static_cast<int>(latencies.size()));
  EXPECT_LE(worst, 1.0);  // the issue's figure
  EXPECT_EQ(closed, kSlow);
}

// At the limit a new connection takes the place of the one that waited longest; when every
// connection is inside a request, it is answered 503.
TEST(ServeLimits, TheConnectionLimitMakesRoomOrAnswers503) {
  test::ServeProcess serve(office({"--max-connections", "4"}));
  ASSERT_GT(serve.port(), 0);
  {
    test::RawClient c(serve.port());
    c.send(test::post_request("/api/v1/robots/a/sync", sync_to_goal(unix_now(), 3.0)));
    ASSERT_EQ(c.read_reply().status, 200);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the server saw it close
  // four idle keep-alive connections; a fifth one is served and the first idle one closed
  std::vector<std::unique_ptr<test::RawClient>> idle;
  for (int i = 0; i < 4; ++i) {
    idle.push_back(std::make_unique<test::RawClient>(serve.port()));
    idle.back()->send(test::get_request("/healthz"));
    ASSERT_EQ(idle.back()->read_reply().status, 200);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // an order of waiting
  }
  {
    test::RawClient fifth(serve.port());
    fifth.send(test::get_request("/healthz"));
    EXPECT_EQ(fifth.read_reply().status, 200);
  }
  EXPECT_TRUE(idle[0]->closed_within(1.0));
  idle.clear();

  // four connections inside long requests (rollouts an hour ahead, one after the other): the
  // next connection gets 503 at once
  const double stamp = unix_now();
  {
    test::RawClient c(serve.port());
    c.send(test::post_request("/api/v1/robots/a/sync", sync_to_goal(stamp, 3.0, -1.0)));
    ASSERT_EQ(c.read_reply().status, 200);
  }
  // the server saw it close (else, on a loaded machine, it is still one of the four at the limit
  // when the fourth long request connects)
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  std::vector<std::unique_ptr<test::RawClient>> busy;
  for (int i = 0; i < 4; ++i) {
    busy.push_back(std::make_unique<test::RawClient>(serve.port()));
    busy.back()->send(test::get_request("/api/v1/robots/a/state?t=" +
                                        test::exact(stamp + 3599.0 - 300.0 * (i % 2))));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // all four taken by workers
  test::RawClient extra(serve.port());
  extra.send(test::get_request("/healthz"));
  const auto reply = extra.read_reply(5.0);
  EXPECT_EQ(reply.status, 503) << reply.headers;
  EXPECT_NE(reply.headers.find("Retry-After: 1"), std::string::npos);
  EXPECT_TRUE(nlohmann::json::parse(reply.body).contains("error"));
  // the long ones are answered all the same
  for (auto& c : busy) EXPECT_EQ(c->read_reply(120.0).status, 200);
}

// Posts `syncs` syncs for each robot of `ids` over a few keep-alive connections; stamps from
// `stamp0` on, 10 ms apart. Returns the number that did not get a 200.
int post_many(int port, const std::vector<std::string>& ids, int syncs, double stamp0) {
  std::atomic<int> failed{0};
  std::vector<std::thread> threads;
  constexpr int kPosters = 4;
  for (int p = 0; p < kPosters; ++p) {
    threads.emplace_back([&, p] {
      httplib::Client c("127.0.0.1", port);
      c.set_keep_alive(true);
      for (int k = 0; k < syncs; ++k)
        for (std::size_t i = static_cast<std::size_t>(p); i < ids.size(); i += kPosters) {
          auto r = c.Post(("/api/v1/robots/" + ids[i] + "/sync").c_str(),
                          sync_to_goal(stamp0 + 0.01 * k, 3.0 + 0.002 * k, 10.0 + (i % 5)),
                          "application/json");
          if (!r || r->status != 200) ++failed;
        }
    });
  }
  for (auto& t : threads) t.join();
  return failed.load();
}

// every robot asks its PSS state once (so each plans and holds a predictor)
int ask_states(int port, const std::vector<std::string>& ids) {
  int failed = 0;
  httplib::Client c("127.0.0.1", port);
  c.set_keep_alive(true);
  for (const auto& id : ids) {
    auto r = c.Get(("/api/v1/robots/" + id + "/state").c_str());
    if (!r || r->status != 200) ++failed;
  }
  return failed;
}

std::vector<std::string> robot_ids(int from, int to) {
  std::vector<std::string> ids;
  for (int i = from; i < to; ++i) {
    std::string id = "r";  // (not "r" + ...: GCC 12 warns wrongly there, -Wrestrict)
    id += std::to_string(i);
    ids.push_back(id);
  }
  return ids;
}

// Descriptors do not grow with robots (<= 64 + connections with 1000 robots), and 1000 robots x
// 100 syncs, once idle past the eviction, leave the resident memory within 20 MiB of where it
// was with 10 robots.
TEST(ServeLimits, DescriptorsAndMemoryDoNotGrowWithRobots) {
  const auto dir = fresh_dir("robots");
  test::ServeProcess serve(office({"--data-dir", dir.string(), "--idle-evict", "4"}));
  ASSERT_GT(serve.port(), 0);
  const double stamp0 = unix_now() - 50.0;
  const int baseline_fds = serve.descriptors();

  // 10 robots with 100 syncs and a predictor each
  ASSERT_EQ(post_many(serve.port(), robot_ids(0, 10), 100, stamp0), 0);
  ASSERT_EQ(ask_states(serve.port(), robot_ids(0, 10)), 0);
  std::this_thread::sleep_for(std::chrono::seconds(1));  // (still well before their eviction)
  const double rss_10 = serve.rss_mib();

  // 990 more
  ASSERT_EQ(post_many(serve.port(), robot_ids(10, 1000), 100, stamp0), 0);
  ASSERT_EQ(ask_states(serve.port(), robot_ids(10, 1000)), 0);
  const double rss_1000 = serve.rss_mib();
  const int fds_1000 = serve.descriptors();
  {
    httplib::Client c("127.0.0.1", serve.port());
    const auto j = nlohmann::json::parse(c.Get("/api/v1/robots")->body);
    EXPECT_EQ(j["robots"].size(), 1000u);
  }

  // idle past the eviction (4 s, swept every second) and a heap trim (every 5 s)
  std::this_thread::sleep_for(std::chrono::seconds(12));
  const double rss_idle = serve.rss_mib();
  std::printf(
      "robots: RSS %.1f MiB with 10, %.1f MiB with 1000, %.1f MiB once idle; descriptors %d "
      "before, %d with 1000 robots\n",
      rss_10, rss_1000, rss_idle, baseline_fds, fds_1000);
  // the 4 posting connections may still be open (keep-alive) when counted
  EXPECT_LE(fds_1000, 64 + 4);
#if defined(__SANITIZE_ADDRESS__)
  // AddressSanitizer keeps freed memory in quarantine: the figure is the release build's
  std::printf("(resident memory not checked under AddressSanitizer)\n");
#else
  EXPECT_LE(rss_idle, rss_10 + 20.0);  // the issue's figure
  EXPECT_GT(rss_1000, rss_idle);       // there was something to give back
#endif

  // and an evicted robot comes back from its log
  httplib::Client c("127.0.0.1", serve.port());
  auto state = c.Get("/api/v1/robots/r500/state");
  ASSERT_TRUE(state);
  EXPECT_EQ(state->status, 200) << state->body;
  auto syncs = c.Get("/api/v1/robots/r500/syncs?limit=30");
  ASSERT_TRUE(syncs);
  EXPECT_EQ(test::line_count(syncs->body), 30);
  EXPECT_EQ(syncs->get_header_value("X-PSS-Next-From"), test::exact(stamp0 + 0.01 * 30));
}

// Syncs for 10 robots at 100/s each; SIGKILL at a random moment; a restart on the same data
// directory has every sync that got a 200 before the kill, in order. 20 kill moments.
TEST(ServeLimits, EverySyncAnsweredBeforeASigkillIsBackAfterTheRestart) {
  constexpr int kRuns = 20, kRobots = 10;
  for (int run = 0; run < kRuns; ++run) {
    const auto dir = fresh_dir("crash-" + std::to_string(run));
    Rng rng(static_cast<std::uint64_t>(1000 + run));
    const double kill_after = rng.uniform(0.2, 1.5);  // s of posting
    std::map<std::string, std::vector<double>> acked;
    {
      test::ServeProcess serve(office({"--data-dir", dir.string()}));
      ASSERT_GT(serve.port(), 0);
      std::atomic<bool> stop{false};
      std::mutex mutex;
      std::vector<std::thread> posters;
      for (int r = 0; r < kRobots; ++r) {
        posters.emplace_back([&, r] {
          std::string id = "c";  // (see robot_ids)
          id += std::to_string(r);
          httplib::Client c("127.0.0.1", serve.port());
          c.set_keep_alive(true);
          const double stamp0 = unix_now();
          auto next = Clock::now();
          for (int k = 0; !stop; ++k) {
            auto res = c.Post(("/api/v1/robots/" + id + "/sync").c_str(),
                              sync_to_goal(stamp0 + 0.01 * k, 3.0), "application/json");
            if (res && res->status == 200 &&
                res->body.find("\"accepted\":true") != std::string::npos) {
              const std::lock_guard lock(mutex);
              acked[id].push_back(stamp0 + 0.01 * k);
            }
            next += std::chrono::milliseconds(10);
            std::this_thread::sleep_until(next);
          }
        });
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(kill_after));
      EXPECT_EQ(serve.kill(SIGKILL), 128 + SIGKILL);
      stop = true;
      for (auto& t : posters) t.join();
    }
    // restarted: each robot's log holds its acknowledged syncs, in order
    test::ServeProcess again(office({"--data-dir", dir.string()}));
    ASSERT_GT(again.port(), 0);
    httplib::Client c("127.0.0.1", again.port());
    std::size_t total = 0;
    for (const auto& [id, stamps] : acked) {
      auto r = c.Get(("/api/v1/robots/" + id + "/syncs?limit=100000").c_str());
      ASSERT_TRUE(r);
      ASSERT_EQ(r->status, 200) << id << ": " << r->body;
      std::istringstream in(r->body);
      const auto logged = read_sync_log(in, id);
      std::size_t j = 0;  // acked stamps appear in the log in the same order
      for (const auto& m : logged)
        if (j < stamps.size() && m.stamp == stamps[j]) ++j;
      EXPECT_EQ(j, stamps.size()) << "run " << run << " " << id << ": " << stamps.size() - j
                                  << " acknowledged syncs missing";
      for (std::size_t i = 1; i < logged.size(); ++i)
        EXPECT_LT(logged[i - 1].stamp, logged[i].stamp);
      total += stamps.size();
    }
    EXPECT_GT(total, 0u) << "run " << run;
    std::printf("crash run %d: killed after %.2f s, %zu acknowledged syncs all back\n", run,
                kill_after, total);
  }
}

}  // namespace
}  // namespace pss
