// The Foxglove WebSocket server in-process on loopback, driven by a Beast client
// (foxglove_ws_client.hpp) and by raw sockets: serverInfo and the channels, a robot advertised
// when it syncs and removed when it is evicted, /map once per subscription, poses and transforms
// equal to the service's prediction at their stamps and at the rate, the scene and the sync; bad
// input (an error status, or a close of that client only), requests that are no Foxglove
// upgrade (400/426), the client beyond --max-foxglove-clients refused with its reason, a client
// that stops reading dropped while another keeps its rate, and the metrics of all that.
#include "pss/server/foxglove_server.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "pss/predictor/planner.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/service.hpp"
#include "server/foxglove_ws_client.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using test::WsClient;
using test::WsFrame;

// whether `done` holds within `seconds` (asked every 20 ms)
bool eventually(const std::function<bool()>& done, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

// a robot in the office's corridor driving towards a goal (the cluster tests' route)
std::string driving_sync(double stamp, double x = 3.0, bool goal = true) {
  std::ostringstream s;
  s.precision(17);
  s << R"({"stamp": )" << stamp << R"(, "pose": {"x": )" << x
    << R"(, "y": 2.0, "theta": 0.0}, "velocity": {"v": 0.3, "omega": 0.0})"
    << (goal ? R"(, "goal": {"x": 8.0, "y": 4.0}})" : "}");
  return s.str();
}

// the service and its Foxglove server on a free port of 127.0.0.1
struct Served {
  explicit Served(FoxgloveOptions options = {}, ServiceOptions service_options = {})
      : planner(test::office()),
        service(test::office(), planner, std::move(service_options), metrics),
        foxglove(service, metrics, options) {
    port = foxglove.bind("127.0.0.1", 0);
    foxglove.start();
  }
  ~Served() { foxglove.stop(); }
  void sync(const std::string& robot, const std::string& body) {
    ASSERT_TRUE(service.submit_sync(robot, body, std::nullopt, "http").accepted);
  }
  Metrics metrics;
  ValueIterationPlanner planner;
  Service service;
  FoxgloveServer foxglove;
  int port = 0;
};

// the message frames of subscription `sub` that come within `seconds`
std::vector<WsFrame> messages_of(WsClient& c, std::uint32_t sub, double seconds) {
  std::vector<WsFrame> out;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  for (;;) {
    const double left =
        std::chrono::duration<double>(end - std::chrono::steady_clock::now()).count();
    if (left <= 0.0) return out;
    const auto f = c.read(left);
    if (!f) return out;
    if (f->is_message() && f->subscription() == sub) out.push_back(*f);
  }
}

// the robot time of a message's {sec, nsec}, read as a decimal the way /state?t= reads it
double stamp_of(const nlohmann::json& timestamp) {
  char text[64];
  std::snprintf(text, sizeof text, "%llu.%09u", timestamp["sec"].get<unsigned long long>(),
                timestamp["nsec"].get<unsigned>());
  return std::stod(text);
}

double yaw_of(const nlohmann::json& q) {
  return 2.0 * std::atan2(q["z"].get<double>(), q["w"].get<double>());
}

// one HTTP exchange on a socket of its own: what the server answered before it closed
std::string raw_exchange(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return "";
  }
  ::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
  std::string out;
  char buf[4096];
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 10000) <= 0) break;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return out;
}

TEST(FoxgloveServer, ServerInfoChannelsAndARobotAdvertisedWhenItSyncs) {
  Served s;
  WsClient c(s.port);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c.protocol(), "foxglove.websocket.v1");
  const auto info = c.read_op("serverInfo");
  ASSERT_TRUE(info);
  EXPECT_EQ((*info)["capabilities"], nlohmann::json({"time"}));  // no clientPublish: no syncs here
  EXPECT_EQ((*info)["supportedEncodings"], nlohmann::json({"json"}));
  ASSERT_NE(c.channel("/map"), 0u);
  ASSERT_NE(c.channel("/tf"), 0u);
  EXPECT_EQ(c.channels.size(), 2u);

  // the robot's channels once it syncs, each with its schema
  s.sync("r1", driving_sync(s.service.now()));
  ASSERT_NE(c.channel("/pss/r1/sync"), 0u);
  std::map<std::string, std::string> schema_of;
  for (const auto& ch : c.advertised) {
    EXPECT_EQ(ch["encoding"], "json");
    EXPECT_EQ(ch["schemaEncoding"], "jsonschema");
    const auto schema = nlohmann::json::parse(ch["schema"].get<std::string>());
    EXPECT_EQ(schema["title"], ch["schemaName"]);
    schema_of[ch["topic"]] = ch["schemaName"];
  }
  EXPECT_EQ(schema_of,
            (std::map<std::string, std::string>{{"/map", "foxglove.Grid"},
                                                {"/tf", "foxglove.FrameTransforms"},
                                                {"/pss/r1/pose", "foxglove.PoseInFrame"},
                                                {"/pss/r1/scene", "foxglove.SceneUpdate"},
                                                {"/pss/r1/sync", "pss.SyncMessage"}}));
  // a client that comes later gets them all at once
  WsClient later(s.port);
  ASSERT_NE(later.channel("/pss/r1/pose"), 0u);
  EXPECT_EQ(later.channels, c.channels);
}

TEST(FoxgloveServer, TheMapComesOncePerSubscription) {
  Served s;
  WsClient c(s.port);
  const std::uint32_t map = c.channel("/map");
  ASSERT_NE(map, 0u);
  ASSERT_TRUE(c.subscribe(7, map));
  auto frames = messages_of(c, 7, 1.5);
  ASSERT_EQ(frames.size(), 1u);
  const auto grid = frames[0].payload();
  EXPECT_EQ(grid["column_count"], test::office().grid().width());
  EXPECT_EQ(grid["frame_id"], "map");
  // again for a new subscription
  ASSERT_TRUE(c.send(R"({"op": "unsubscribe", "subscriptionIds": [7]})", false));
  ASSERT_TRUE(c.subscribe(8, map));
  EXPECT_EQ(messages_of(c, 8, 1.0).size(), 1u);
}

TEST(FoxgloveServer, PosesAndTransformsAreTheStateAtTheirStampAtTheRate) {
  Served s;
  s.sync("r1", driving_sync(s.service.now() - 1.0));
  WsClient c(s.port);
  const std::uint32_t pose = c.channel("/pss/r1/pose"), tf = c.channel("/tf");
  ASSERT_NE(pose, 0u);
  ASSERT_TRUE(c.subscribe(1, pose));
  ASSERT_TRUE(c.subscribe(2, tf));
  // 2 s at 10 Hz: 20 ticks (21 where the window's ends both meet one); a loaded 2-core machine may
  // skip a few (a tick whose robot is still predicting the last one is skipped), not most
  std::vector<WsFrame> poses, transforms;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (std::chrono::steady_clock::now() < end) {
    const auto f = c.read(0.5);
    if (!f || !f->is_message()) continue;
    (f->subscription() == 1 ? poses : transforms).push_back(*f);
  }
  EXPECT_GE(poses.size(), 14u);
  EXPECT_LE(poses.size(), 21u);
  ASSERT_FALSE(transforms.empty());

  // each pose is the service's prediction at its stamp (the same predictor at the same time:
  // equal; 1 mm is the issue's bound), and its header carries the same stamp
  for (const auto& f : poses) {
    const auto j = f.payload();
    const double t = stamp_of(j["timestamp"]);
    EXPECT_EQ(f.timestamp(), j["timestamp"]["sec"].get<std::uint64_t>() * 1000000000ull +
                                 j["timestamp"]["nsec"].get<std::uint64_t>());
    const Prediction p = s.service.predict("r1", t, true, false);
    EXPECT_NEAR(j["pose"]["position"]["x"].get<double>(), p.pss->pose.x, 1e-3);
    EXPECT_NEAR(j["pose"]["position"]["y"].get<double>(), p.pss->pose.y, 1e-3);
    // a yaw through its quaternion and back: a few ulps
    EXPECT_NEAR(yaw_of(j["pose"]["orientation"]), p.pss->pose.theta, 1e-9);
  }
  // the robot drives: its poses move on
  EXPECT_GT(poses.back().payload()["pose"]["position"]["x"].get<double>(),
            poses.front().payload()["pose"]["position"]["x"].get<double>());
  // /tf: map -> r1/base_link (PSS) and map -> r1/extrapolated, each as predicted at its stamp
  const auto j = transforms.back().payload();
  ASSERT_EQ(j["transforms"].size(), 2u);
  const double t = stamp_of(j["transforms"][0]["timestamp"]);
  const Prediction p = s.service.predict("r1", t, true, true);
  for (const auto& tr : j["transforms"]) {
    EXPECT_EQ(tr["parent_frame_id"], "map");
    const bool pss = tr["child_frame_id"] == "r1/base_link";
    EXPECT_TRUE(pss || tr["child_frame_id"] == "r1/extrapolated") << tr.dump();
    const Pose2& want = pss ? p.pss->pose : p.extrapolation->pose;
    EXPECT_NEAR(tr["translation"]["x"].get<double>(), want.x, 1e-3);  // as above
    EXPECT_NEAR(tr["translation"]["y"].get<double>(), want.y, 1e-3);
  }
}

TEST(FoxgloveServer, TheSceneAndTheNewestSync) {
  Served s;
  const double stamp = s.service.now() - 0.5;
  s.sync("r1", driving_sync(stamp));
  WsClient c(s.port);
  ASSERT_TRUE(c.subscribe(1, c.channel("/pss/r1/scene")));
  ASSERT_TRUE(c.subscribe(2, c.channel("/pss/r1/sync")));
  std::vector<WsFrame> scenes, syncs;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(1500);
  while (std::chrono::steady_clock::now() < end) {
    const auto f = c.read(0.5);
    if (f && f->is_message()) (f->subscription() == 1 ? scenes : syncs).push_back(*f);
  }
  ASSERT_FALSE(scenes.empty());
  std::set<std::string> ids;
  const auto scene = scenes.back().payload();
  for (const auto& e : scene["entities"]) ids.insert(e["id"]);
  // the robot, PSS's path to the goal, the goal, the spread (the sync has no plan of its own)
  EXPECT_EQ(ids, (std::set<std::string>{"r1/robot", "r1/predicted_path", "r1/goal", "r1/spread"}));
  // the sync once, as taken, until the next one
  ASSERT_EQ(syncs.size(), 1u);
  EXPECT_EQ(syncs[0].payload()["stamp"], stamp);
  s.sync("r1", driving_sync(stamp + 0.25, 3.1));
  const auto next = messages_of(c, 2, 1.0);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].payload()["stamp"], stamp + 0.25);
}

TEST(FoxgloveServer, AnEvictedRobotIsUnadvertisedAndComesBackWhenItSyncsAgain) {
  ServiceOptions options;
  options.idle_evict = 0.5;
  Served s({}, options);
  WsClient c(s.port);
  ASSERT_NE(c.channel("/tf"), 0u);
  s.sync("r1", driving_sync(s.service.now()));
  ASSERT_NE(c.channel("/pss/r1/pose"), 0u);
  const std::set<std::uint32_t> ids = {c.channels["/pss/r1/pose"], c.channels["/pss/r1/scene"],
                                       c.channels["/pss/r1/sync"]};
  // nobody watches it: evicted after 0.5 s idle (sweeps every 0.125 s)
  const auto gone = c.read_op("unadvertise", 5.0);
  ASSERT_TRUE(gone);
  EXPECT_EQ((*gone)["channelIds"].get<std::set<std::uint32_t>>(), ids);
  EXPECT_EQ(s.foxglove.channels(), 2u);
  c.channels.clear();
  s.sync("r1", driving_sync(s.service.now(), 3.2));
  const std::uint32_t again = c.channel("/pss/r1/pose");
  ASSERT_NE(again, 0u);
  EXPECT_EQ(ids.count(again), 0u);  // new channel ids
}

TEST(FoxgloveServer, BadFramesGetAnErrorStatusOrCloseThatClientOnly) {
  Served s;
  s.sync("r1", driving_sync(s.service.now()));
  WsClient watcher(s.port);
  ASSERT_TRUE(watcher.subscribe(1, watcher.channel("/pss/r1/pose")));

  // an unknown op, an unsupported one, a channel that does not exist, a subscription id in use,
  // client message data: an error status each, and the connection goes on
  WsClient c(s.port);
  const std::uint32_t pose = c.channel("/pss/r1/pose");
  const auto error_for = [&](const std::string& frame, bool binary) -> std::string {
    if (!c.send(frame, binary)) return "(not sent)";
    const auto st = c.read_op("status", 5.0);
    if (!st) return "(no status)";
    EXPECT_EQ((*st)["level"], 2);
    return (*st)["message"];
  };
  EXPECT_EQ(error_for(R"({"op": "dance"})", false), "unknown op \"dance\"");
  EXPECT_NE(error_for(R"({"op": "advertise", "channels": []})", false).find("clientPublish"),
            std::string::npos);
  EXPECT_EQ(
      error_for(R"({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": 999}]})", false),
      "subscribe: no channel 999");
  ASSERT_TRUE(c.subscribe(5, pose));
  EXPECT_EQ(
      error_for(R"({"op": "subscribe", "subscriptions": [{"id": 5, "channelId": 1}]})", false),
      "subscribe: subscription id 5 is in use");
  EXPECT_NE(error_for(std::string("\x01\x01\x00\x00\x00{}", 7), true).find("clientPublish"),
            std::string::npos);
  EXPECT_FALSE(messages_of(c, 5, 1.0).empty());  // still subscribed, still served

  // a frame that is not JSON closes that client (1007); one over 256 KiB too (1009)
  WsClient bad(s.port);
  ASSERT_TRUE(bad.send("this is not json{", false));
  ASSERT_TRUE(bad.ended(5.0));
  EXPECT_EQ(bad.close_reason().code, 1007);
  EXPECT_NE(std::string(bad.close_reason().reason.c_str()).find("malformed message"),
            std::string::npos);
  WsClient huge(s.port);
  huge.send(std::string(300 * 1024, 'x'), false);
  ASSERT_TRUE(huge.ended(5.0));
  EXPECT_EQ(huge.close_reason().code, 1009);

  // the others go on, and the server takes new clients
  EXPECT_FALSE(messages_of(watcher, 1, 1.0).empty());
  WsClient after(s.port);
  EXPECT_TRUE(after.read_op("serverInfo"));
  EXPECT_EQ(s.foxglove.counters().closed_malformed, 2u);
  EXPECT_EQ(s.foxglove.counters().errors, 5u);
}

TEST(FoxgloveServer, ARequestThatIsNoFoxgloveUpgradeIsAnsweredAndClosed) {
  Served s;
  // plain HTTP: 426 with the upgrade it wants and a JSON error
  const std::string get = raw_exchange(s.port, "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(get.rfind("HTTP/1.1 426", 0), 0u) << get;
  EXPECT_NE(get.find("Upgrade: websocket"), std::string::npos) << get;
  EXPECT_NE(get.find(R"({"error":"this is PSS's Foxglove WebSocket port)"), std::string::npos)
      << get;
  const std::string post = raw_exchange(
      s.port, "POST /api/v1/robots/r1/sync HTTP/1.1\r\nHost: x\r\nContent-Length: 2\r\n\r\n{}");
  EXPECT_EQ(post.rfind("HTTP/1.1 426", 0), 0u) << post;
  // a WebSocket upgrade without the subprotocol: 400 saying which it expects
  const std::string upgrade = raw_exchange(
      s.port,
      "GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
  EXPECT_EQ(upgrade.rfind("HTTP/1.1 400", 0), 0u) << upgrade;
  EXPECT_NE(upgrade.find("expected foxglove.websocket.v1"), std::string::npos) << upgrade;
  EXPECT_FALSE(WsClient(s.port, "").ok());
  EXPECT_FALSE(WsClient(s.port, "foxglove.sdk.v1").ok());
  // not HTTP at all: 400
  const std::string junk = raw_exchange(s.port, "\x16\x03\x01\x02\x00\x01\x00\x01\xfc\r\n\r\n");
  EXPECT_EQ(junk.rfind("HTTP/1.1 400", 0), 0u) << junk;
  // the server goes on
  EXPECT_TRUE(WsClient(s.port).read_op("serverInfo"));
  EXPECT_EQ(s.foxglove.counters().rejected, 6u);
}

TEST(FoxgloveServer, TheClientBeyondTheLimitIsRefusedWithAReason) {
  FoxgloveOptions options;
  options.max_clients = 2;
  Served s(options);
  auto first = std::make_unique<WsClient>(s.port);
  WsClient second(s.port);
  ASSERT_TRUE(first->read_op("serverInfo"));
  ASSERT_TRUE(second.read_op("serverInfo"));
  WsClient third(s.port);
  ASSERT_TRUE(third.ok());  // the handshake completes, so that it reads why it is closed
  ASSERT_TRUE(third.ended(5.0));
  EXPECT_EQ(third.close_reason().code, 1013);  // try again later
  EXPECT_EQ(std::string(third.close_reason().reason.c_str()),
            "too many Foxglove clients: 2 are connected (--max-foxglove-clients 2); retry later");
  EXPECT_EQ(s.foxglove.counters().refused, 1u);
  // a place freed is taken
  first.reset();
  ASSERT_TRUE(eventually([&] { return s.foxglove.clients() == 1; }, 5.0));
  WsClient fourth(s.port);
  EXPECT_TRUE(fourth.read_op("serverInfo"));
  EXPECT_FALSE(fourth.ended(0.5));
  EXPECT_EQ(s.foxglove.clients(), 2u);
}

// a WebSocket client on a raw socket with a small receive buffer that subscribes and then never
// reads again
class NonReader {
 public:
  NonReader(int port, const std::vector<std::uint32_t>& channels) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    const int small = 4096;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return;
    const std::string upgrade =
        "GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
        "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n";
    ::send(fd_, upgrade.data(), upgrade.size(), MSG_NOSIGNAL);
    // the 101's header, byte by byte (nothing after it is read)
    std::string head;
    char ch;
    while (head.find("\r\n\r\n") == std::string::npos && ::recv(fd_, &ch, 1, 0) == 1) head += ch;
    ok_ = head.rfind("HTTP/1.1 101", 0) == 0;
    nlohmann::json subs = nlohmann::json::array();
    for (std::size_t i = 0; i < channels.size(); ++i)
      subs.push_back({{"id", i}, {"channelId", channels[i]}});
    send_masked(nlohmann::json{{"op", "subscribe"}, {"subscriptions", subs}}.dump());
  }
  ~NonReader() { ::close(fd_); }
  bool ok() const { return ok_; }
  // whether the server ended the connection (the socket reads its end once the buffer drains)
  bool closed_by_server() {
    char buf[65536];
    for (;;) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 0) <= 0) return false;
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) return true;
    }
  }

 private:
  // a client's text frame, masked as RFC 6455 wants (a zero mask: the payload as it is)
  void send_masked(const std::string& text) {
    std::string frame = "\x81";
    if (text.size() < 126) {
      frame += static_cast<char>(0x80 | text.size());
    } else {
      frame += static_cast<char>(0x80 | 126);
      frame += static_cast<char>(text.size() >> 8);
      frame += static_cast<char>(text.size() & 0xFF);
    }
    frame += std::string(4, '\0');
    frame += text;
    ::send(fd_, frame.data(), frame.size(), MSG_NOSIGNAL);
  }
  int fd_ = -1;
  bool ok_ = false;
};

TEST(FoxgloveServer, AClientThatStopsReadingIsDroppedWhileAnotherKeepsItsRate) {
  FoxgloveOptions options;
  options.stall_timeout = 1.0;
  options.socket_send_buffer = 16 * 1024;  // the map (about 200 KB) cannot all wait in the kernel
  Served s(options);
  s.sync("r1", driving_sync(s.service.now()));
  WsClient fast(s.port);
  const std::uint32_t pose = fast.channel("/pss/r1/pose");
  ASSERT_NE(pose, 0u);
  ASSERT_TRUE(fast.subscribe(1, pose));
  NonReader slow(s.port, {fast.channel("/map"), fast.channel("/tf"), pose});
  ASSERT_TRUE(slow.ok());

  // over 3 s: the slow one dropped after its write stalled for 1 s, the fast one at its rate
  const auto start = std::chrono::steady_clock::now();
  const auto frames = messages_of(fast, 1, 3.0);
  EXPECT_EQ(s.foxglove.counters().dropped_stalled, 1u);
  EXPECT_TRUE(slow.closed_by_server());
  // 30 ticks in 3 s at 10 Hz; a loaded 2-core machine may skip a few (see above)
  EXPECT_GE(frames.size(), 22u)
      << "in " << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
      << " s";
  EXPECT_EQ(s.foxglove.clients(), 1u);
  // the metrics say so
  const std::string text = s.metrics.prometheus();
  EXPECT_NE(text.find("pss_foxglove_clients 1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("pss_foxglove_clients_dropped_total{reason=\"stalled\"} 1\n"),
            std::string::npos);
  EXPECT_NE(text.find("pss_foxglove_messages_total "), std::string::npos);
  EXPECT_NE(text.find("pss_foxglove_send_seconds_bucket{le=\"0.02\"} "), std::string::npos);
}

TEST(FoxgloveServer, OptionsOutOfRangeAreRefused) {
  Metrics metrics;
  const ValueIterationPlanner planner(test::office());
  Service service(test::office(), planner, {}, metrics);
  FoxgloveOptions options;
  options.rate = 31.0;
  EXPECT_THROW(FoxgloveServer(service, metrics, options), Error);
  options.rate = 0.0;
  EXPECT_THROW(FoxgloveServer(service, metrics, options), Error);
  options.rate = 10.0;
  options.max_clients = 0;
  EXPECT_THROW(FoxgloveServer(service, metrics, options), Error);
  FoxgloveServer ok(service, metrics, {});
  EXPECT_THROW(ok.bind("not an address", 0), Error);
}

}  // namespace
}  // namespace pss
