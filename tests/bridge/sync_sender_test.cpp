// Sync delivery to a server: the URL forms, the requests as the server's route takes them, the
// answers counted, and a server that is down: nothing lost but what a newer message replaced,
// delivery resumed when it is back. Against a small in-process HTTP server on loopback.
#include "pss/bridge/sync_sender.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "bridge/processes.hpp"
#include "gtest/gtest.h"

// after Eigen (see sync_sender.cpp)
#include <httplib.h>

namespace pss::bridge {
namespace {

TEST(SyncSender, ServerUrls) {
  const ServerUrl a = parse_server_url("http://127.0.0.1:8080");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 8080);
  EXPECT_EQ(a.prefix, "");
  const ServerUrl b = parse_server_url("http://pss.example/fleet/");
  EXPECT_EQ(b.host, "pss.example");
  EXPECT_EQ(b.port, 80);
  EXPECT_EQ(b.prefix, "/fleet");
  const ServerUrl c = parse_server_url("http://[::1]:9000");
  EXPECT_EQ(c.host, "::1");
  EXPECT_EQ(c.port, 9000);
  for (const char* bad : {"127.0.0.1:8080", "https://x", "http://", "http://:80", "http://h:0",
                          "http://h:99999", "http://h:8o", "http://[::1"})
    EXPECT_THROW(parse_server_url(bad), Error) << bad;
  const UdpTarget u = parse_udp_target("127.0.0.1:9999");
  EXPECT_EQ(u.host, "127.0.0.1");
  EXPECT_EQ(u.port, 9999);
  for (const char* bad : {"127.0.0.1", ":9", "h:x"}) EXPECT_THROW(parse_udp_target(bad), Error);
}

SyncMessage sync(const std::string& robot, double stamp) {
  SyncMessage m;
  m.robot = robot;
  m.stamp = stamp;
  m.pose = {1.0, 2.0, 0.5};
  m.v = 0.3;
  return m;
}

// a stand-in for `pss serve`'s sync route: takes what is newer, says "older" otherwise, 401
// without the token
class FakeServer {
 public:
  explicit FakeServer(int port = 0) {
    server_.Post(R"(/api/v1/robots/([^/]+)/sync)",
                 [this](const httplib::Request& req, httplib::Response& res) {
                   const std::lock_guard lock(mutex_);
                   if (req.get_header_value("Authorization") != "Bearer secret") {
                     res.status = 401;
                     res.set_content(R"({"error": "wrong sync token"})", "application/json");
                     return;
                   }
                   const SyncMessage m = parse_sync(std::string_view(req.body));
                   const std::string robot = req.matches[1];
                   const bool newer = !newest_.contains(robot) || m.stamp > newest_[robot];
                   if (newer) newest_[robot] = m.stamp;
                   bodies_.push_back(robot + "@" + std::to_string(m.stamp));
                   res.set_content(newer ? R"({"accepted": true, "reason": "accepted"})"
                                         : R"({"accepted": false, "reason": "older"})",
                                   "application/json");
                 });
    port_ = port == 0 ? server_.bind_to_any_port("127.0.0.1")
                      : (server_.bind_to_port("127.0.0.1", port) ? port : -1);
    thread_ = std::thread([this] { server_.listen_after_bind(); });
  }
  ~FakeServer() {
    server_.stop();
    thread_.join();
  }
  int port() const { return port_; }
  std::vector<std::string> bodies() {
    const std::lock_guard lock(mutex_);
    return bodies_;
  }

 private:
  httplib::Server server_;
  std::thread thread_;
  int port_ = 0;
  std::mutex mutex_;
  std::map<std::string, double> newest_;
  std::vector<std::string> bodies_;
};

TEST(SyncSender, DeliversEachMessageAndCountsTheAnswers) {
  FakeServer server;
  BridgeLog log("test: ");
  std::mutex mutex;
  std::vector<SyncOutcome> outcomes;
  SenderOptions options;
  options.token = "secret";
  SyncSender sender(parse_server_url("http://127.0.0.1:" + std::to_string(server.port())), options,
                    log, [&](const SyncOutcome& o) {
                      const std::lock_guard lock(mutex);
                      outcomes.push_back(o);
                    });
  sender.send(sync("a", 10.0));
  ASSERT_TRUE(sender.flush(10.0));
  sender.send(sync("a", 9.0));  // older: the server drops it
  sender.send(sync("b", 10.0));
  ASSERT_TRUE(sender.flush(10.0));
  const SenderCounters c = sender.counters();
  EXPECT_EQ(c.queued, 3u);
  EXPECT_EQ(c.accepted, 2u);
  EXPECT_EQ(c.dropped, 1u);
  EXPECT_EQ(c.rejected, 0u);
  EXPECT_EQ(c.failed, 0u);
  EXPECT_EQ(c.pending, 0u);
  EXPECT_EQ(server.bodies().size(), 3u);
  const std::lock_guard lock(mutex);
  ASSERT_EQ(outcomes.size(), 3u);
  EXPECT_EQ(outcomes[0].robot, "a");
  EXPECT_TRUE(outcomes[0].accepted);
  EXPECT_EQ(outcomes[0].status, 200);
}

TEST(SyncSender, AWrongTokenIsRejectedNotRetried) {
  FakeServer server;
  BridgeLog log("test: ");
  SenderOptions options;
  options.token = "wrong";
  SyncSender sender(parse_server_url("http://127.0.0.1:" + std::to_string(server.port())), options,
                    log);
  sender.send(sync("a", 10.0));
  ASSERT_TRUE(sender.flush(10.0));
  EXPECT_EQ(sender.counters().rejected, 1u);
  EXPECT_EQ(sender.counters().failed, 0u);
  EXPECT_EQ(server.bodies().size(), 0u);
}

TEST(SyncSender, WhileTheServerIsDownTheNewestMessageWaitsAndGoesWhenItIsBack) {
  const int port = test::free_port();  // a server that is not there yet
  BridgeLog log("test: ");
  SenderOptions options;
  options.token = "secret";
  options.backoff_min = 0.05;
  options.backoff_max = 0.2;  // retried often enough for the test to see it back quickly
  SyncSender sender(parse_server_url("http://127.0.0.1:" + std::to_string(port)), options, log);
  for (int k = 0; k < 5; ++k) sender.send(sync("a", 10.0 + k));
  sender.send(sync("b", 10.0));
  // nothing answers: the tries fail, only the newest of each robot waits
  EXPECT_FALSE(sender.flush(0.5));
  SenderCounters c = sender.counters();
  EXPECT_GT(c.failed, 0u);
  EXPECT_FALSE(c.server_reachable);
  EXPECT_EQ(c.pending, 2u);
  EXPECT_EQ(c.superseded, 4u);
  // the server comes: both robots' newest arrive, nothing else
  FakeServer server(port);
  ASSERT_EQ(server.port(), port);
  ASSERT_TRUE(sender.flush(10.0));
  c = sender.counters();
  EXPECT_TRUE(c.server_reachable);
  EXPECT_EQ(c.accepted, 2u);
  auto bodies = server.bodies();
  std::sort(bodies.begin(), bodies.end());
  EXPECT_EQ(bodies, (std::vector<std::string>{"a@14.000000", "b@10.000000"}));
}

TEST(SyncSender, DatagramsCarryTheRobotAndTheToken) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  socklen_t n = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  BridgeLog log("test: ");
  SenderOptions options;
  options.token = "secret";
  options.udp = parse_udp_target("127.0.0.1:" + std::to_string(ntohs(a.sin_port)));
  SyncSender sender(parse_server_url("http://127.0.0.1:1"), options, log);
  sender.send(sync("a", 10.0));
  char buffer[2048];
  const ssize_t got = ::recv(fd, buffer, sizeof buffer, 0);
  ::close(fd);
  ASSERT_GT(got, 0);
  const auto j = nlohmann::json::parse(std::string(buffer, static_cast<std::size_t>(got)));
  EXPECT_EQ(j["robot"], "a");
  EXPECT_EQ(j["token"], "secret");
  EXPECT_EQ(parse_sync(j).stamp, 10.0);
  EXPECT_EQ(sender.counters().accepted, 1u);
}

}  // namespace
}  // namespace pss::bridge
