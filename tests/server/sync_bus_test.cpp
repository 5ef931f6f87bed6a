// The sync bus on NATS JetStream: --nats values, clear failures when nothing answers, replicas
// starting at once that all find the one stream, another stream over its subjects, publishes
// in order (a stale expectation is refused and answered with the stream's newest), the robot's
// older messages read back, deliveries (the newest of each robot, then every new one), and two
// services over one stream answering the same numbers, one of them started late; UDP syncs
// through the same path; the stream gone and back; a sync timed out while the server is paused,
// stored after all, and its retry a duplicate. Against a nats-server of the test's own (skipped
// when it is not installed).
#include "pss/server/sync_bus.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <nats/nats.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>

#include <condition_variable>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "office_fixture.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/service.hpp"
#include "pss/server/service_error.hpp"
#include "pss/server/udp_intake.hpp"
#include "server/cluster_process.hpp"
#include "server/run_process.hpp"

namespace pss {
namespace {

using test::stamps_of;

std::string sync_line(double stamp, double x = 3.0) {
  SyncMessage m;
  m.stamp = stamp;
  m.pose = {x, 2.0, 0.0};
  m.v = 0.3;
  m.goal = Eigen::Vector2d(8.0, 4.0);
  return to_json(m).dump();
}

std::filesystem::path test_dir() {
  return test::output_dir() / "sync_bus" /
         ::testing::UnitTest::GetInstance()->current_test_info()->name();
}

NatsOptions options_for(const test::NatsProcess& nats, double timeout = 2.0) {
  NatsOptions o;
  o.servers = {nats.url()};
  o.keep_per_robot = 100;
  o.timeout = timeout;
  return o;
}

// what a bus delivers, for a test to wait on
struct Deliveries {
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<StoredSync> all;
  SyncBus::Deliver sink() {
    return [this](const StoredSync& s) {
      {
        const std::lock_guard lock(mutex);
        all.push_back(s);
      }
      changed.notify_all();
    };
  }
  // whether `n` have come within `seconds`
  bool wait_for(std::size_t n, double seconds) {
    std::unique_lock lock(mutex);
    return changed.wait_for(lock, std::chrono::duration<double>(seconds),
                            [&] { return all.size() >= n; });
  }
};

TEST(NatsServers, ParsesCommaListsAndNamesTheBadOne) {
  EXPECT_EQ(parse_nats_servers("nats://127.0.0.1:4222"),
            std::vector<std::string>{"nats://127.0.0.1:4222"});
  EXPECT_EQ(parse_nats_servers("nats-1:4222,nats://nats-2:4223"),
            (std::vector<std::string>{"nats://nats-1:4222", "nats://nats-2:4223"}));
  for (const char* bad : {"", "nats://", "http://a:1", "nats://a", "nats://a:0", "nats://a:99999",
                          "nats://a:1,", "nats://a b:1"}) {
    try {
      parse_nats_servers(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--nats: '"), std::string::npos) << e.what();
    }
  }
}

TEST(NatsServers, NothingListeningIsOneClearError) {
  NatsOptions o;
  o.servers = {"nats://127.0.0.1:" + std::to_string(test::free_port())};
  try {
    connect_nats(o);
    ADD_FAILURE() << "connected to nothing";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--nats: cannot reach nats://127.0.0.1:"),
              std::string::npos)
        << e.what();
  }
}

TEST(NatsServers, ServeRefusesBadNatsOptionsWithOneLine) {
  const std::string world = "--world " + test::office_manifest().string();
  const std::string nothing = "nats://127.0.0.1:" + std::to_string(test::free_port());
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--nats not-a-url", "--nats: 'not-a-url' is not a nats://HOST:PORT URL"},
      {"--nats " + nothing + " --data-dir /tmp/x", "--data-dir: not used with --nats"},
      {"--nats " + nothing + " --nats-keep 0", "--nats-keep"},
      {"--nats " + nothing, "--nats: cannot reach " + nothing},
  };
  for (const auto& [args, message] : cases) {
    const auto r = test::run_pss("serve " + world + " --port 0 " + args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_EQ(test::line_count(r.err), 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << args << ": " << r.err;
  }
}

class SyncBusTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const auto why = test::missing_cluster_programs(false); !why.empty()) GTEST_SKIP() << why;
    std::filesystem::remove_all(test_dir());
    nats_ = std::make_unique<test::NatsProcess>(test_dir() / "nats");
    ASSERT_TRUE(test::listening(nats_->port()));
  }
  std::unique_ptr<test::NatsProcess> nats_;
};

TEST_F(SyncBusTest, PublishesInOrderAndAnswersAStaleExpectationWithTheNewest) {
  const auto bus = connect_nats(options_for(*nats_));
  const Published first = bus->publish("a", sync_line(10.0), 0);
  ASSERT_TRUE(first.stored);
  EXPECT_EQ(first.newest.seq, 1u);
  EXPECT_EQ(first.newest.message.robot, "a");
  // another replica that has not seen it yet expects none: refused, and told of it
  const Published stale = bus->publish("a", sync_line(11.0), 0);
  EXPECT_FALSE(stale.stored);
  EXPECT_EQ(stale.newest.seq, 1u);
  EXPECT_EQ(stale.newest.message.stamp, 10.0);
  // with the right expectation it goes in; robots are independent
  EXPECT_TRUE(bus->publish("a", sync_line(11.0), 1).stored);
  EXPECT_TRUE(bus->publish("b", sync_line(5.0), 0).stored);
  EXPECT_FALSE(bus->publish("a", sync_line(12.0), 1).stored);
  const Published third = bus->publish("a", sync_line(12.0), 2);
  ASSERT_TRUE(third.stored);
  EXPECT_EQ(third.newest.seq, 4u);

  // read back: the newest few, stamps bounded, slices with their continuation
  EXPECT_EQ(stamps_of(bus->tail("a", 2)), (std::vector<double>{11.0, 12.0}));
  EXPECT_EQ(stamps_of(bus->tail("a", 10, 11.5)), (std::vector<double>{10.0, 11.0}));
  EXPECT_TRUE(bus->tail("nobody", 5).empty());
  const auto slice = bus->slice("a", 10.5, std::nullopt, 1);
  EXPECT_EQ(slice->count(), 1u);
  ASSERT_TRUE(slice->next_from().has_value());
  EXPECT_EQ(*slice->next_from(), 12.0);
  std::string text;
  ASSERT_TRUE(slice->read(0, static_cast<std::size_t>(slice->size()), text));
  EXPECT_EQ(parse_sync(std::string_view(text.substr(0, text.find('\n')))).stamp, 11.0);
  EXPECT_EQ(bus->slice("b", std::nullopt, std::nullopt, 10)->count(), 1u);
}

TEST_F(SyncBusTest, ReplicasStartingTogetherAllFindTheOneStream) {
  // a cluster's replicas start at once: each either makes the stream or finds the one another
  // made, whatever the server answers while that one is being made ("subjects overlap")
  for (int round = 0; round < 3; ++round) {
    const test::NatsProcess nats(test_dir() / ("nats-" + std::to_string(round)));
    ASSERT_TRUE(test::listening(nats.port()));
    std::vector<std::thread> replicas;
    std::vector<std::string> errors(8);
    for (std::size_t k = 0; k < errors.size(); ++k)
      replicas.emplace_back([&, k] {
        try {
          connect_nats(options_for(nats));
        } catch (const std::exception& e) {
          errors[k] = e.what();
        }
      });
    for (auto& r : replicas) r.join();
    for (std::size_t k = 0; k < errors.size(); ++k)
      EXPECT_EQ(errors[k], "") << "round " << round << ", replica " << k;
  }
}

TEST_F(SyncBusTest, AnotherStreamHoldingTheSubjectsIsOneClearError) {
  // an operator's stream of another name over pss.sync.*: PSS cannot make its own, and says so
  natsConnection* nc = nullptr;
  ASSERT_EQ(natsConnection_ConnectTo(&nc, nats_->url().c_str()), NATS_OK);
  jsCtx* js = nullptr;
  ASSERT_EQ(natsConnection_JetStream(&js, nc, nullptr), NATS_OK);
  jsStreamConfig sc;
  jsStreamConfig_Init(&sc);
  const char* subjects[] = {"pss.sync.*"};
  sc.Name = "SOMEONE_ELSES";
  sc.Subjects = subjects;
  sc.SubjectsLen = 1;
  jsStreamInfo* si = nullptr;
  ASSERT_EQ(js_AddStream(&si, js, &sc, nullptr, nullptr), NATS_OK);
  jsStreamInfo_Destroy(si);
  jsCtx_Destroy(js);
  natsConnection_Destroy(nc);
  try {
    connect_nats(options_for(*nats_));
    ADD_FAILURE() << "connected over another stream's subjects";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cannot create the stream PSS_SYNCS"), std::string::npos) << what;
    EXPECT_NE(what.find("overlap"), std::string::npos) << what;
  }
}

TEST_F(SyncBusTest, DeliversTheNewestOfEachRobotThenEveryNewOne) {
  const auto writer = connect_nats(options_for(*nats_));
  for (int k = 0; k < 3; ++k)
    writer->publish("a", sync_line(10.0 + k), static_cast<std::uint64_t>(k));
  writer->publish("b", sync_line(7.0), 0);

  // a replica that starts now: the newest of a and b, before start() returns
  const auto reader = connect_nats(options_for(*nats_));
  Deliveries got;
  reader->start(got.sink());
  {
    const std::lock_guard lock(got.mutex);
    ASSERT_EQ(got.all.size(), 2u);
    std::map<std::string, double> newest;
    for (const auto& s : got.all) newest[s.message.robot] = s.message.stamp;
    EXPECT_EQ(newest, (std::map<std::string, double>{{"a", 12.0}, {"b", 7.0}}));
  }
  // then every new one, as it comes (10 s: far more than a delivery on loopback takes)
  writer->publish("a", sync_line(13.0), 3);
  ASSERT_TRUE(got.wait_for(3, 10.0));
  {
    const std::lock_guard lock(got.mutex);
    EXPECT_EQ(got.all.back().message.stamp, 13.0);
    EXPECT_EQ(got.all.back().seq, 5u);
  }
  reader->stop();
  writer->publish("a", sync_line(14.0), 5);
  // (nothing more after stop(): half a second is long enough for a delivery to show)
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const std::lock_guard lock(got.mutex);
  EXPECT_EQ(got.all.size(), 3u);
}

class SyncBusServiceTest : public test::OfficeTest {
 protected:
  void SetUp() override {
    if (const auto why = test::missing_cluster_programs(false); !why.empty()) GTEST_SKIP() << why;
    std::filesystem::remove_all(test_dir());
    nats_ = std::make_unique<test::NatsProcess>(test_dir() / "nats");
  }
  // a replica: a service over a bus of its own
  struct Replica {
    std::unique_ptr<SyncBus> bus;
    Metrics metrics;
    std::unique_ptr<Service> service;
  };
  std::unique_ptr<Replica> replica(double timeout = 2.0) {
    auto r = std::make_unique<Replica>();
    r->bus = connect_nats(options_for(*nats_, timeout));
    ServiceOptions o;
    o.bus = r->bus.get();
    o.idle_evict = 0.0;
    o.clock = [] { return 100.0; };
    r->service = std::make_unique<Service>(*world_, *planner_, o, r->metrics);
    return r;
  }
  static std::string sync_at(double stamp, int k) {
    std::ostringstream s;
    s.precision(17);
    s << R"({"stamp": )" << stamp << R"(, "pose": {"x": )" << 3.0 + 0.05 * k
      << R"(, "y": 2.0, "theta": 0.1}, "velocity": {"v": 0.3, "omega": 0.02}, "goal": {"x": 8.0, "y": 4.0}})";
    return s.str();
  }
  std::unique_ptr<test::NatsProcess> nats_;
};

TEST_F(SyncBusServiceTest, ReplicasAnswerTheSameNumbersAndALateOneCatchesUp) {
  auto one = replica();
  auto two = replica();
  // syncs to either replica, alternately; each sees the other's
  for (int k = 0; k < 12; ++k) {
    auto& to = (k % 2 == 0 ? one : two)->service;
    const SyncResult r = to->submit_sync("r", sync_at(90.0 + 0.5 * k, k), std::nullopt, "http");
    ASSERT_TRUE(r.accepted) << k;
  }
  // a replica that has not seen the newest yet finds it in the stream: "older", not a fork
  const SyncResult older = one->service->submit_sync("r", sync_at(91.0, 0), std::nullopt, "http");
  EXPECT_FALSE(older.accepted);
  EXPECT_EQ(older.reason, "older");
  auto three = replica();  // started late: only the newest is delivered, the rest read back

  // the newest is everywhere (5 s: deliveries on loopback take milliseconds, a loaded machine
  // may hold them up)
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (std::chrono::steady_clock::now() < deadline &&
         one->service->predict("r", 97.0, false, true).sync.stamp != 95.5)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const auto a = one->service->predict("r", 97.0, true, true);
  for (auto* other : {two.get(), three.get()}) {
    const auto b = other->service->predict("r", 97.0, true, true);
    EXPECT_EQ(b.sync.stamp, 95.5);
    EXPECT_EQ(b.pss->pose.x, a.pss->pose.x);
    EXPECT_EQ(b.pss->pose.y, a.pss->pose.y);
    EXPECT_EQ(b.pss->pose.theta, a.pss->pose.theta);
    EXPECT_EQ(b.pss->v, a.pss->v);
    EXPECT_EQ(b.extrapolation->pose.x, a.extrapolation->pose.x);
    const auto syncs = other->service->syncs("r", std::nullopt, std::nullopt, 100);
    EXPECT_EQ(syncs->count(), 12u);
  }
}

TEST_F(SyncBusServiceTest, UdpSyncsArePublishedThroughTheSamePath) {
  auto one = replica();
  auto two = replica();
  UdpIntake udp(*one->service, one->metrics, "127.0.0.1", 0);
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(udp.port()));
  ::inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
  std::string datagram = sync_at(90.0, 0);
  datagram.insert(1, R"("robot": "u", )");
  ::sendto(fd, datagram.data(), datagram.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
  ::close(fd);
  // on the other replica, from the stream (5 s: loopback takes milliseconds, a loaded machine
  // may hold the intake thread up)
  std::optional<Prediction> seen;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!seen && std::chrono::steady_clock::now() < deadline) {
    try {
      seen = two->service->predict("u", 91.0, false, true);
    } catch (const ServiceError&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ASSERT_TRUE(seen);
  EXPECT_EQ(seen->sync.stamp, 90.0);
  // the intake counts the sync once JetStream's ack is back, which may come after the other
  // replica has it from the stream: waited for under the same deadline
  while (one->metrics.syncs("udp", SyncOutcome::accepted) == 0 &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(one->metrics.syncs("udp", SyncOutcome::accepted), 1u);
}

TEST_F(SyncBusServiceTest, WithoutTheStreamSyncsAre503AndViewingGoesOn) {
  auto one = replica();
  ASSERT_TRUE(one->service->submit_sync("r", sync_at(90.0, 0), std::nullopt, "http").accepted);
  ASSERT_TRUE(one->service->predict("r", 92.0, true, false).pss);
  nats_->stop();
  // the connection's loss is seen at once (the server closes it); 5 s for a loaded machine
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  int status = 0;
  std::string message;
  for (int k = 1; std::chrono::steady_clock::now() < deadline; ++k) {
    try {
      one->service->submit_sync("r", sync_at(90.0 + k, k), std::nullopt, "http");
    } catch (const ServiceError& e) {
      status = e.status();
      message = e.what();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(status, 503);
  EXPECT_NE(message.find("NATS JetStream"), std::string::npos) << message;
  EXPECT_TRUE(one->service->predict("r", 93.0, true, true).pss);

  // back: syncs go in again (the client reconnects every 250 ms; 20 s for a loaded machine)
  ASSERT_TRUE(nats_->start());
  bool accepted = false;
  const auto back = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!accepted && std::chrono::steady_clock::now() < back) {
    try {
      accepted = one->service->submit_sync("r", sync_at(99.0, 9), std::nullopt, "http").accepted;
    } catch (const ServiceError&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  EXPECT_TRUE(accepted);
  const auto syncs = one->service->syncs("r", std::nullopt, std::nullopt, 100);
  EXPECT_GE(syncs->count(), 2u);  // the first and the last, and any accepted before the stop
  std::string text;
  ASSERT_TRUE(syncs->read(0, static_cast<std::size_t>(syncs->size()), text));
  EXPECT_NE(text.find("\"stamp\":99.0"), std::string::npos) << text;
}

// nats-server paused (SIGSTOP): the connection stays up, the publish waits for its
// acknowledgement and gets none in time, so the sync answers 503; the server, resumed, reads the
// publish from its socket and stores it after all. A retry of that sync is then a duplicate (the
// replica takes the stream's newest and compares) and the stream holds it once; syncs flow again.
TEST_F(SyncBusServiceTest, ASyncTimedOutWhileTheServerIsPausedIs503AndItsRetryIsNotStoredTwice) {
  // a short acknowledgement time-out, so that the test pauses the server for half a second only
  constexpr double kTimeout = 0.5;
  auto one = replica(kTimeout);
  ASSERT_TRUE(one->service->submit_sync("r", sync_at(90.0, 0), std::nullopt, "http").accepted);
  const pid_t pid = nats_->pid();
  ASSERT_GT(pid, 0);
  // whatever happens below, the server runs again before it is stopped (a paused one would not
  // take the SIGTERM that stops it)
  struct Resume {
    pid_t pid;
    ~Resume() { ::kill(pid, SIGCONT); }
  } resume{pid};
  ASSERT_EQ(::kill(pid, SIGSTOP), 0);
  // the stop takes effect a moment after kill() returns: waited for (the server is our child)
  int stopped = 0;
  ASSERT_EQ(::waitpid(pid, &stopped, WUNTRACED), pid);
  ASSERT_TRUE(WIFSTOPPED(stopped));
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  std::string message;
  try {
    one->service->submit_sync("r", sync_at(91.0, 1), std::nullopt, "http");
  } catch (const ServiceError& e) {
    status = e.status();
    message = e.what();
  }
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(::kill(pid, SIGCONT), 0);
  EXPECT_EQ(status, 503);
  EXPECT_NE(message.find("did not acknowledge"), std::string::npos) << message;
  // it waited for the time-out (less 50 ms: the client's timer may fire that much early; its
  // start is taken just before the publish)
  EXPECT_GE(waited, kTimeout - 0.05);

  // the retry, as a client told 503 sends it: a duplicate when the paused server stored the first
  // try once resumed, accepted when it did not; never stored twice (a few seconds: the resumed
  // server answers at once, a loaded machine may take longer)
  std::optional<SyncResult> retry;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!retry && std::chrono::steady_clock::now() < deadline) {
    try {
      retry = one->service->submit_sync("r", sync_at(91.0, 1), std::nullopt, "http");
    } catch (const ServiceError&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  ASSERT_TRUE(retry);
  EXPECT_TRUE(retry->accepted || retry->reason == "duplicate") << retry->reason;
  std::printf("the sync timed out while nats-server was paused; its retry: %s\n",
              retry->reason.c_str());
  std::fflush(stdout);
  EXPECT_TRUE(one->service->submit_sync("r", sync_at(92.0, 2), std::nullopt, "http").accepted);
  // the stream holds 90, 91 and 92 once each: a publish expecting no message of r is refused and
  // told of the newest, whose stream sequence is 3 (the stream holds robot r only)
  const auto probe = connect_nats(options_for(*nats_));
  const Published newest = probe->publish("r", sync_line(93.0), 0);
  EXPECT_FALSE(newest.stored);
  EXPECT_EQ(newest.newest.seq, 3u);
  EXPECT_EQ(newest.newest.message.stamp, 92.0);
  EXPECT_EQ(stamps_of(probe->tail("r", 10)), (std::vector<double>{90.0, 91.0, 92.0}));
}

}  // namespace
}  // namespace pss
