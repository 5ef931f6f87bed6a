// Viewer work for one robot delays neither its syncs nor other robots: while 8 clients ask for
// robot A's state at alternating times 3000-3600 s past its newest sync (each a long rollout,
// restarted by every new sync), robot B's state answers with p99 <= 50 ms and syncs for A are
// taken with p99 <= 100 ms, over HTTP and UDP. In-process, on the real clock.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>

#include "gtest/gtest.h"
#include "office_fixture.hpp"
#include "pss/server/http_server.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/service.hpp"
#include "pss/server/udp_intake.hpp"
#include "server/serve_process.hpp"

// after Eigen (see http_server.cpp)
#include <httplib.h>

namespace pss {
namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// a robot driving along x without a goal: PSS keeps sensing and deciding for as long as it is
// rolled out (with a goal it would stop there), so an hour ahead costs seconds
std::string driving_sync(double stamp, double x, const std::string& extra = "") {
  std::ostringstream s;
  s.precision(17);
  s << R"({"stamp": )" << stamp << R"(, "pose": {"x": )" << x
    << R"(, "y": 0.0, "theta": 0.0}, "velocity": {"v": 0.4, "omega": 0.0})" << extra << "}";
  return s.str();
}

class IsolationTest : public test::OfficeTest {};

TEST_F(IsolationTest, ViewerWorkForOneRobotDelaysNeitherSyncsNorOtherRobots) {
  Metrics metrics;
  Service service(*world_, *planner_, {}, metrics);
  HttpServer http(service, metrics, nullptr);
  const int port = http.bind("127.0.0.1", 0);
  http.start();
  UdpIntake udp(service, metrics, "127.0.0.1", 0);
  ASSERT_EQ(
      service.submit_sync("a", driving_sync(service.now(), 3.0), std::nullopt, "http").accepted,
      true);
  ASSERT_EQ(
      service.submit_sync("b", driving_sync(service.now(), 5.0), std::nullopt, "http").accepted,
      true);

  std::atomic<bool> stop{false};
  std::atomic<int> viewer_answers{0}, errors{0}, http_accepted{0};
  std::atomic<double> a_stamp{service.now()};  // A's newest sync, as its posters set it
  std::mutex mutex;
  std::vector<double> b_states, a_http_syncs, a_udp_syncs;
  std::vector<std::thread> threads;

  // 8 viewers of A, each alternating between 3000 and 3600 s past A's newest sync
  for (int v = 0; v < 8; ++v) {
    threads.emplace_back([&, v] {
      httplib::Client c("127.0.0.1", port);
      c.set_read_timeout(120, 0);
      for (int k = v; !stop; ++k) {
        const double t = a_stamp.load() + (k % 2 == 0 ? 3000.0 : 3599.0) - 0.01 * v;
        auto r = c.Get(("/api/v1/robots/a/state?t=" + test::exact(t)).c_str());
        if (r && r->status == 200) {
          ++viewer_answers;
        } else if (!stop) {
          ++errors;
        }
      }
    });
  }

  // B's state, back to back with a pause
  threads.emplace_back([&] {
    httplib::Client c("127.0.0.1", port);
    while (!stop) {
      const auto t0 = Clock::now();
      auto r = c.Get("/api/v1/robots/b/state");
      const double dt = since(t0);
      if (!r || r->status != 200) ++errors;
      {
        const std::lock_guard lock(mutex);
        b_states.push_back(dt);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });

  // A's syncs at 10 Hz over HTTP and at 10 Hz over UDP, by turns 50 ms apart from one poster, so
  // that each is newer than the one before (two posters would race, a UDP sync now and then
  // overtaking an HTTP one stamped before it); a UDP one is timed from sending until the service
  // has taken it
  threads.emplace_back([&] {
    httplib::Client c("127.0.0.1", port);
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(udp.port()));
    ::inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
    const auto taken = [&] {
      return metrics.syncs("udp", SyncOutcome::accepted) + metrics.syncs("udp", SyncOutcome::stale);
    };
    while (!stop) {
      const double stamp = service.now();
      auto t0 = Clock::now();
      auto r = c.Post("/api/v1/robots/a/sync", driving_sync(stamp, 3.0), "application/json");
      double dt = since(t0);
      a_stamp = stamp;
      if (!r || r->status != 200) ++errors;
      if (r && r->body.find("\"accepted\":true") != std::string::npos) ++http_accepted;
      {
        const std::lock_guard lock(mutex);
        a_http_syncs.push_back(dt);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));

      const std::uint64_t before = taken();
      const std::string d = driving_sync(service.now(), 3.0, R"(, "robot": "a")");
      t0 = Clock::now();
      ::sendto(fd, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
      while (taken() == before && since(t0) < 5.0)
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      dt = since(t0);
      {
        const std::lock_guard lock(mutex);
        a_udp_syncs.push_back(dt);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ::close(fd);
  });

  std::this_thread::sleep_for(std::chrono::seconds(12));
  stop = true;
  for (auto& t : threads) t.join();
  http.stop();
  udp.stop();

  const double b99 = test::quantile(b_states, 0.99), http99 = test::quantile(a_http_syncs, 0.99),
               udp99 = test::quantile(a_udp_syncs, 0.99);
  std::printf(
      "isolation: %d long answers for A; B state p99 %.1f ms (%zu), A syncs p99 HTTP %.1f ms "
      "(%zu), UDP %.1f ms (%zu)\n",
      viewer_answers.load(), 1000 * b99, b_states.size(), 1000 * http99, a_http_syncs.size(),
      1000 * udp99, a_udp_syncs.size());
  EXPECT_EQ(errors.load(), 0);
  // each was newer than the one before it: all accepted (a datagram may still be lost on a
  // loaded loopback: 9 in 10 for UDP)
  EXPECT_EQ(http_accepted.load(), static_cast<int>(a_http_syncs.size()));
  EXPECT_GE(metrics.syncs("udp", SyncOutcome::accepted), a_udp_syncs.size() * 9 / 10);
  EXPECT_GE(viewer_answers.load(), 2);       // A's viewers were served (and kept a core busy)
  EXPECT_LE(viewer_answers.load(), 12 * 8);  // and their answers were long ones
  // the issue's figures, on 2 cores with the viewers' rollouts and this test's clients
  EXPECT_LE(b99, 0.050);
  EXPECT_LE(http99, 0.100);
  EXPECT_LE(udp99, 0.100);
  EXPECT_GE(b_states.size(), 100u);  // enough samples for a p99 to mean something
  EXPECT_GE(a_udp_syncs.size(), 50u);
}

}  // namespace
}  // namespace pss
