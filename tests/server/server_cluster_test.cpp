// Many machines (DESIGN.md): deploy/local-cluster.sh as a user runs it — nats-server with
// JetStream, `pss serve --nats` replicas and nginx in front of them. A replica killed with
// SIGKILL while robots post and viewers watch loses no acknowledged sync and leaves no robot
// without an answer; restarted, it catches up and answers what the others answer. With NATS
// stopped syncs answer 503 and viewing goes on; with NATS back syncs flow again. A replica's
// memory with 1000 robots in the stream stays within the single server's bounds. --nats-keep N
// keeps a robot's newest N syncs. nginx's own answers are JSON errors; the script stops on
// SIGINT when a script started it in the background. With --foxglove-port every replica serves
// Foxglove for every robot, and nginx passes the WebSocket on.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "server/cluster_process.hpp"
#include "server/foxglove_ws_client.hpp"
#include "server/serve_process.hpp"
#include "test_util.hpp"

// after Eigen (see http_server.cpp)
#include <httplib.h>

namespace pss {
namespace {

std::filesystem::path test_dir() {
  return test::output_dir() / "cluster" /
         ::testing::UnitTest::GetInstance()->current_test_info()->name();
}

// robot k's sync of round `round`: driving along the office's corridor towards one goal
std::string sync_body(double stamp, int round) {
  std::ostringstream s;
  s.precision(17);
  s << R"({"stamp": )" << stamp << R"(, "pose": {"x": )" << 3.0 + 0.05 * round
    << R"(, "y": 2.0, "theta": 0.0}, "velocity": {"v": 0.3, "omega": 0.0},)"
    << R"( "goal": {"x": 8.0, "y": 4.0}})";
  return s.str();
}

std::string robot(int k) {
  std::string id = "r";  // (not "r" + ...: GCC 12 warns wrongly there, -Wrestrict)
  id += std::to_string(k);
  return id;
}

std::unique_ptr<httplib::Client> client(int port) {
  auto c = std::make_unique<httplib::Client>("127.0.0.1", port);
  c->set_keep_alive(true);
  // a frame or a state on a loaded 2-core machine takes well under this
  c->set_read_timeout(30, 0);
  return c;
}

httplib::Result post_sync(httplib::Client& c, const std::string& id, double stamp, int round) {
  return c.Post(("/api/v1/robots/" + id + "/sync").c_str(), sync_body(stamp, round),
                "application/json");
}

// the stamps of the robot's syncs that a replica lists
std::set<double> listed_stamps(int port, const std::string& id) {
  std::set<double> out;
  auto r = client(port)->Get(("/api/v1/robots/" + id + "/syncs?limit=100000").c_str());
  if (!r || r->status != 200) return out;
  std::istringstream in(r->body);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.insert(nlohmann::json::parse(line)["stamp"].get<double>());
  return out;
}

// the newest stamp of each robot, as a replica lists them
std::map<std::string, double> newest_stamps(int port) {
  std::map<std::string, double> out;
  auto r = client(port)->Get("/api/v1/robots");
  if (!r || r->status != 200) {
    ADD_FAILURE() << "GET /api/v1/robots on port " << port << ": "
                  << (r ? std::to_string(r->status) + " " + r->body
                        : httplib::to_string(r.error()));
    return out;
  }
  const auto robots = nlohmann::json::parse(r->body);
  for (const auto& j : robots["robots"])
    out[j["id"].get<std::string>()] = j["sync"]["stamp"].get<double>();
  return out;
}

// `pss serve --nats` of its own (a replica restarted, or one more); stopped when it goes
class Replica {
 public:
  Replica(const std::string& name, int port, const std::string& nats,
          const std::vector<std::string>& options)
      : port_(port) {
    std::vector<std::string> args = {
        PSS_BINARY,           "serve",  "--world", test::office_manifest().string(), "--port",
        std::to_string(port), "--nats", nats};
    args.insert(args.end(), options.begin(), options.end());
    process_ = std::make_unique<test::Process>(name, args);
  }
  ~Replica() { process_->stop(SIGTERM); }
  Replica(const Replica&) = delete;
  Replica& operator=(const Replica&) = delete;
  // it takes connections once it has caught up with the stream (two minutes: the world loads
  // slowly on a loaded 2-core machine)
  bool ready() const {
    return test::wait_for([&] { return test::listening(port_); }, 120.0);
  }
  pid_t pid() const { return process_->pid(); }
  int port() const { return port_; }

 private:
  int port_;
  std::unique_ptr<test::Process> process_;
};

// the options every replica of these tests runs with: one render thread each (three replicas
// share two cores)
const std::vector<std::string> kServeOptions = {"--render-threads", "1"};

TEST(Cluster, AKilledReplicaLosesNoSyncAndCatchesUpWhenRestarted) {
  if (const auto why = test::missing_cluster_programs(); !why.empty()) GTEST_SKIP() << why;
  test::LocalCluster cluster(test_dir(), 3, kServeOptions);
  ASSERT_TRUE(cluster.started()) << cluster.output();
  constexpr int kRobots = 20, kRounds = 12, kKillAt = 4, kPosters = 4, kViewers = 2;
  const double stamp0 = test::unix_now() - 10.0;

  // every robot's first sync, so that viewers find them all
  {
    auto c = client(cluster.port());
    for (int k = 0; k < kRobots; ++k) {
      auto r = post_sync(*c, robot(k), stamp0, 0);
      ASSERT_TRUE(r);
      ASSERT_EQ(r->status, 200) << r->body;
    }
  }

  // posters and viewers through nginx; replica-2 killed when the posters are a third through
  std::mutex mutex;
  std::map<std::string, std::set<double>> acknowledged;  // syncs that got a 200
  for (int k = 0; k < kRobots; ++k) acknowledged[robot(k)].insert(stamp0);
  std::atomic<int> sync_failures{0}, view_failures{0}, views{0}, progress{0};
  std::atomic<bool> posting{true};
  std::vector<std::thread> threads;
  for (int p = 0; p < kPosters; ++p)
    threads.emplace_back([&, p] {
      auto c = client(cluster.port());
      for (int round = 1; round <= kRounds; ++round) {
        for (int k = p; k < kRobots; k += kPosters) {
          const double stamp = stamp0 + 0.5 * round;
          auto r = post_sync(*c, robot(k), stamp, round);
          if (r && r->status == 200) {
            const std::lock_guard lock(mutex);
            acknowledged[robot(k)].insert(stamp);
          } else {
            ++sync_failures;
          }
        }
        if (p == 0) progress = round;
      }
    });
  for (int v = 0; v < kViewers; ++v)
    threads.emplace_back([&, v] {
      auto c = client(cluster.port());
      for (int i = v; posting; ++i) {
        const std::string base = "/api/v1/robots/" + robot(i % kRobots);
        auto state = c->Get((base + "/state").c_str());
        auto frame = c->Get((base + "/frame.png?width=160&height=120").c_str());
        views += 2;
        view_failures +=
            (state && state->status == 200 ? 0 : 1) + (frame && frame->status == 200 ? 0 : 1);
      }
    });
  while (progress < kKillAt) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const pid_t killed = cluster.pid_of("replica-2");
  ASSERT_GT(killed, 0);
  ASSERT_EQ(::kill(killed, SIGKILL), 0);
  for (int p = 0; p < kPosters; ++p) threads[static_cast<std::size_t>(p)].join();
  posting = false;
  for (std::size_t t = kPosters; t < threads.size(); ++t) threads[t].join();
  std::printf("cluster: %d syncs failed, %d of %d views failed around the kill\n",
              sync_failures.load(), view_failures.load(), views.load());
  std::fflush(stdout);  // (before the next fork: a child would write it out again)
  // at most what was in flight at the kill: one request of each client (nginx passes the others
  // to the next replica)
  EXPECT_LE(sync_failures + view_failures, kPosters + kViewers);

  // every acknowledged sync is listed by each surviving replica
  for (const int k : {1, 3}) {
    for (const auto& [id, stamps] : acknowledged) {
      const auto listed = listed_stamps(cluster.replica_port(k), id);
      for (const double s : stamps)
        EXPECT_TRUE(listed.count(s)) << "replica-" << k << " lacks " << id << " @ " << s;
    }
  }
  // and every robot still answers through nginx
  auto c = client(cluster.port());
  for (int k = 0; k < kRobots; ++k) {
    const std::string base = "/api/v1/robots/" + robot(k);
    auto state = c->Get((base + "/state").c_str());
    ASSERT_TRUE(state);
    EXPECT_EQ(state->status, 200) << state->body;
    auto frame = c->Get((base + "/frame.png?width=160&height=120").c_str());
    ASSERT_TRUE(frame);
    EXPECT_EQ(frame->status, 200);
  }

  // a frame with an explicit t: the same ETag from every replica, the repeat from nginx's cache
  const double t = stamp0 + 0.5 * kRounds + 1.0;
  const std::string frame_path =
      "/api/v1/robots/r0/frame.png?width=160&height=120&t=" + test::exact(t);
  auto direct_1 = client(cluster.replica_port(1))->Get(frame_path.c_str());
  auto direct_3 = client(cluster.replica_port(3))->Get(frame_path.c_str());
  ASSERT_TRUE(direct_1 && direct_3);
  EXPECT_EQ(direct_1->get_header_value("Cache-Control"), "public, max-age=1");
  EXPECT_EQ(direct_1->get_header_value("ETag"), direct_3->get_header_value("ETag"));
  EXPECT_EQ(direct_1->body, direct_3->body);
  auto first = c->Get(frame_path.c_str());
  auto repeat = c->Get(frame_path.c_str());
  ASSERT_TRUE(first && repeat);
  EXPECT_EQ(first->status, 200);
  // (the repeat follows at once: well within the second the frame may be cached)
  EXPECT_EQ(repeat->get_header_value("X-Cache-Status"), "HIT");
  // frames of "now" pass nginx's cache by: looked up, the viewers of one robot asking at once
  // would all but one wait on the cache lock for an entry never stored (no-cache), for
  // proxy_cache_lock_timeout (5 s); passed by, each is drawn or taken from the replica's frame
  // cache at once (a 160 x 120 frame: tens of milliseconds, far below 5 s even under the
  // sanitizers on a loaded machine)
  {
    const std::string now_path = "/api/v1/robots/r0/frame.png?width=160&height=120";
    std::vector<std::thread> viewers;
    std::vector<int> status(8, 0);
    std::vector<std::string> cache_status(8);
    std::vector<double> took(8, 0.0);
    for (std::size_t v = 0; v < status.size(); ++v)
      viewers.emplace_back([&, v] {
        const auto begin = std::chrono::steady_clock::now();
        auto r = client(cluster.port())->Get(now_path.c_str());
        took[v] = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
        if (r) {
          status[v] = r->status;
          cache_status[v] = r->get_header_value("X-Cache-Status");
        }
      });
    for (auto& v : viewers) v.join();
    for (std::size_t v = 0; v < status.size(); ++v) {
      EXPECT_EQ(status[v], 200) << v;
      EXPECT_EQ(cache_status[v], "BYPASS") << v;
      EXPECT_LT(took[v], 5.0) << v;
    }
  }

  // replica-2 back on its port: it catches up from the stream and answers the same numbers
  Replica restarted("replica-2-restarted", cluster.replica_port(2), cluster.nats_url(),
                    kServeOptions);
  ASSERT_TRUE(restarted.ready());
  const auto newest = newest_stamps(cluster.replica_port(1));
  ASSERT_EQ(newest.size(), static_cast<std::size_t>(kRobots));
  EXPECT_EQ(newest_stamps(cluster.replica_port(2)), newest);
  EXPECT_EQ(newest_stamps(cluster.replica_port(3)), newest);
  for (const auto& [id, stamp] : newest) {
    const std::string path = "/api/v1/robots/" + id + "/state?t=" + test::exact(stamp + 2.0);
    std::vector<std::string> bodies;
    for (int k = 1; k <= 3; ++k) {
      auto r = client(cluster.replica_port(k))->Get(path.c_str());
      ASSERT_TRUE(r);
      ASSERT_EQ(r->status, 200) << r->body;
      bodies.push_back(r->body);
    }
    EXPECT_EQ(bodies[1], bodies[0]) << id;
    EXPECT_EQ(bodies[2], bodies[0]) << id;
    EXPECT_EQ(listed_stamps(cluster.replica_port(2), id), acknowledged[id]) << id;
  }
}

TEST(Cluster, SyncsAre503WhileNatsIsDownAndFlowAgainWhenItIsBack) {
  if (const auto why = test::missing_cluster_programs(); !why.empty()) GTEST_SKIP() << why;
  std::optional<test::LocalCluster> cluster;
  cluster.emplace(test_dir(), 2, kServeOptions);
  ASSERT_TRUE(cluster->started()) << cluster->output();
  auto c = client(cluster->port());
  const double stamp0 = test::unix_now() - 10.0;
  // syncs that got a 200, and those answered 503: JetStream may have stored one of those after
  // all (a publish taken just as the server went, its acknowledgement lost with it)
  std::map<std::string, std::set<double>> acknowledged, refused_503;
  int round = 0;
  const auto post_round = [&] {
    ++round;
    int failed = 0;
    for (const std::string id : {"a", "b", "c"}) {
      const double stamp = stamp0 + 0.5 * round;
      auto r = post_sync(*c, id, stamp, round);
      if (r && r->status == 200)
        acknowledged[id].insert(stamp);
      else
        ++failed;
      if (r && r->status == 503) refused_503[id].insert(stamp);
    }
    return failed;
  };
  for (int k = 0; k < 3; ++k) ASSERT_EQ(post_round(), 0);

  // NATS stopped: syncs answer 503 with a JSON error (the replicas see the connection close at
  // once; 10 s for a loaded machine)
  const pid_t nats = cluster->pid_of("nats");
  ASSERT_GT(nats, 0);
  ::kill(nats, SIGTERM);
  const auto down = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  int refused = 0;
  std::string error;
  for (int k = 0; std::chrono::steady_clock::now() < down; ++k) {
    // (a robot of its own: one taken before the server went is acknowledged like any other)
    const double stamp = stamp0 + 0.01 * k;
    auto r = post_sync(*c, "probe", stamp, 0);
    if (r && r->status == 200) acknowledged["probe"].insert(stamp);
    if (r && r->status == 503) {
      refused_503["probe"].insert(stamp);
      refused = r->status;
      error = nlohmann::json::parse(r->body)["error"].get<std::string>();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(refused, 503);
  EXPECT_NE(error.find("JetStream"), std::string::npos) << error;
  // viewing goes on, from the replicas' memory
  for (const std::string id : {"a", "b", "c"}) {
    auto state = c->Get(("/api/v1/robots/" + id + "/state").c_str());
    ASSERT_TRUE(state);
    EXPECT_EQ(state->status, 200) << state->body;
    auto frame = c->Get(("/api/v1/robots/" + id + "/frame.png?width=160&height=120").c_str());
    ASSERT_TRUE(frame);
    EXPECT_EQ(frame->status, 200);
  }

  // NATS back on its store: syncs are taken again (the replicas reconnect every 250 ms; 20 s
  // for a loaded machine)
  test::Process restarted("nats-restarted",
                          {"nats-server", "-c", (cluster->dir() / "nats.conf").string()});
  // (the script stops it)
  std::ofstream(cluster->dir() / "pids" / "nats.pid") << restarted.pid() << "\n";
  ASSERT_TRUE(test::wait_for([&] { return test::listening(cluster->nats_port()); }, 20.0));
  const auto back = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (post_round() != 0 && std::chrono::steady_clock::now() < back)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  for (int k = 0; k < 3; ++k) EXPECT_EQ(post_round(), 0);

  // nothing acknowledged is lost, and both replicas consume the stream again (the consumer of
  // the restarted server is made anew after a missed heartbeat of 1 s: 20 s for a loaded
  // machine)
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (newest_stamps(cluster->replica_port(1)) != newest_stamps(cluster->replica_port(2)) &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(newest_stamps(cluster->replica_port(1)), newest_stamps(cluster->replica_port(2)));
  // every acknowledged sync is listed, and nothing else but those answered 503
  std::set<std::string> ids;
  for (const auto* syncs : {&acknowledged, &refused_503})
    for (const auto& [id, stamps] : *syncs) ids.insert(id);
  for (const int k : {1, 2})
    for (const std::string& id : ids) {
      const auto listed = listed_stamps(cluster->replica_port(k), id);
      for (const double s : acknowledged[id])
        EXPECT_TRUE(listed.count(s)) << "replica-" << k << " lacks " << id << " @ " << s;
      for (const double s : listed)
        EXPECT_TRUE(acknowledged[id].count(s) || refused_503[id].count(s))
            << "replica-" << k << " lists " << id << " @ " << s << ", never sent";
    }

  // SIGTERM to the script stops everything it started and clears the pid files
  std::vector<pid_t> pids;
  for (const std::string name : {"nats", "nginx", "replica-1", "replica-2"}) {
    pids.push_back(cluster->pid_of(name));
    EXPECT_GT(pids.back(), 0) << name;
  }
  const std::filesystem::path pid_dir = cluster->dir() / "pids";
  cluster.reset();
  restarted.stop(SIGTERM);  // reaped here (the script signalled it)
  EXPECT_TRUE(std::filesystem::is_empty(pid_dir));
  for (const pid_t pid : pids) EXPECT_NE(::kill(pid, 0), 0) << pid << " still runs";
}

// --nats-keep N: the stream keeps each robot's newest N syncs (JetStream's MaxMsgsPerSubject,
// set when the replica creates the stream), and GET .../syncs lists those
TEST(Cluster, NatsKeepBoundsTheSyncsKeptPerRobot) {
  if (const auto why = test::missing_cluster_programs(false); !why.empty()) GTEST_SKIP() << why;
  std::filesystem::remove_all(test_dir());  // a fresh store: an existing stream is used as it is
  test::NatsProcess nats(test_dir() / "nats");
  ASSERT_TRUE(test::listening(nats.port()));
  constexpr int kKeep = 5, kSyncs = 12, kOther = 3;
  std::vector<std::string> options = kServeOptions;
  options.insert(options.end(), {"--nats-keep", std::to_string(kKeep)});
  Replica replica("keep", test::free_port(), nats.url(), options);
  ASSERT_TRUE(replica.ready());
  const double stamp0 = test::unix_now() - 20.0;
  auto c = client(replica.port());
  std::set<double> newest, other;
  for (int k = 0; k < kSyncs; ++k) {
    auto r = post_sync(*c, "kept", stamp0 + 0.5 * k, k);
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    if (k >= kSyncs - kKeep) newest.insert(stamp0 + 0.5 * k);
  }
  // the bound is per robot: another robot's few are all kept
  for (int k = 0; k < kOther; ++k) {
    auto r = post_sync(*c, "other", stamp0 + 0.5 * k, k);
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    other.insert(stamp0 + 0.5 * k);
  }
  EXPECT_EQ(listed_stamps(replica.port(), "kept"), newest);
  EXPECT_EQ(listed_stamps(replica.port(), "other"), other);
}

// the deploy files are valid as they stand: nginx.conf with a private prefix, the three-node
// JetStream config with its node named
TEST(Cluster, TheDeployConfigsAreValidAsTheyStand) {
  if (const auto why = test::missing_cluster_programs(); !why.empty()) GTEST_SKIP() << why;
  const auto prefix = test_dir();
  std::filesystem::remove_all(prefix);
  for (const char* sub : {"logs", "tmp", "cache"})
    std::filesystem::create_directories(prefix / sub);
  const std::filesystem::path deploy = std::filesystem::path(PSS_CLUSTER_SCRIPT).parent_path();
  test::Process nginx("nginx-t", {test::on_path("nginx") ? "nginx" : "/usr/sbin/nginx", "-t", "-p",
                                  prefix.string(), "-c", (deploy / "nginx.conf").string()});
  EXPECT_EQ(nginx.stop(0), 0) << nginx.err();  // (signal 0: only waits for it to end)
  test::Process nats("nats-t", {"nats-server", "-t", "-c", (deploy / "nats-cluster.conf").string()},
                     {"PSS_NATS_NODE=nats-1"});
  EXPECT_EQ(nats.stop(0), 0) << nats.err();
  EXPECT_NE((nats.out() + nats.err()).find("is valid"), std::string::npos) << nats.err();
}

// deploy/local-cluster.sh --foxglove-port: a Foxglove client through nginx, and one on each
// replica, sees every robot, whichever replica took its syncs, and gets its messages
TEST(Cluster, EveryReplicaServesFoxgloveForEveryRobotAndNginxPassesItOn) {
  if (const auto why = test::missing_cluster_programs(); !why.empty()) GTEST_SKIP() << why;
  test::LocalCluster cluster(test_dir(), 2, kServeOptions, false, true);
  ASSERT_TRUE(cluster.started()) << cluster.output();
  ASSERT_GT(cluster.foxglove_port(), 0);
  // robots spread over the replicas by nginx's hash of their ids
  constexpr int kRobots = 6;
  const double stamp = test::unix_now() - 1.0;
  {
    auto c = client(cluster.port());
    for (int k = 0; k < kRobots; ++k) {
      auto r = post_sync(*c, robot(k), stamp, 0);
      ASSERT_TRUE(r);
      ASSERT_EQ(r->status, 200) << r->body;
    }
  }
  const auto sees_all = [&](int port, const std::string& who) {
    test::WsClient ws(port);
    ASSERT_TRUE(ws.ok()) << who;
    EXPECT_EQ(ws.protocol(), "foxglove.websocket.v1") << who;
    for (int k = 0; k < kRobots; ++k)
      ASSERT_NE(ws.channel("/pss/" + robot(k) + "/pose", 20.0), 0u) << who << ": " << robot(k);
    // and the messages of one of them
    ASSERT_TRUE(ws.subscribe(1, ws.channels["/pss/" + robot(kRobots - 1) + "/pose"]));
    int messages = 0;
    for (int i = 0; i < 200 && messages < 3; ++i) {
      const auto f = ws.read(5.0);
      if (!f) break;
      if (f->is_message() && f->subscription() == 1) ++messages;
    }
    EXPECT_EQ(messages, 3) << who;
  };
  sees_all(cluster.foxglove_port(), "through nginx");
  sees_all(cluster.replica_foxglove_port(1), "replica 1");
  sees_all(cluster.replica_foxglove_port(2), "replica 2");
  // nginx passes a plain request on to a replica, which answers it 426
  auto r = client(cluster.foxglove_port())->Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 426) << r->body;
}

// what nginx answers itself is JSON, as what the replicas answer (DESIGN.md): a body over the
// replicas' 64 KiB 413 (it was nginx's HTML page for the 20 MiB a user sent), a header over
// their 16 KiB 400, no replica up 502; a body at the limit passes to the replica, which answers it
TEST(Cluster, WhatNginxAnswersItselfIsAJsonError) {
  if (const auto why = test::missing_cluster_programs(); !why.empty()) GTEST_SKIP() << why;
  test::LocalCluster cluster(test_dir(), 1, kServeOptions);
  ASSERT_TRUE(cluster.started()) << cluster.output();
  const auto json_error = [](const httplib::Result& r, int status, const std::string& what) {
    ASSERT_TRUE(r) << what << ": " << httplib::to_string(r.error());
    EXPECT_EQ(r->status, status) << what << ": " << r->body.substr(0, 300);
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/json") << what;
    const auto j = nlohmann::json::parse(r->body, nullptr, false);
    EXPECT_TRUE(j.is_object() && j.contains("error") && j["error"].is_string())
        << what << ": " << r->body.substr(0, 300);
  };
  const auto post = [&](std::size_t bytes) {
    return client(cluster.port())
        ->Post("/api/v1/robots/r1/sync", std::string(bytes, ' '), "application/json");
  };
  json_error(post(20u << 20), 413, "a 20 MiB body");
  json_error(post(64 * 1024 + 1), 413, "a body one byte over 64 KiB");
  json_error(post(64 * 1024), 400, "a body of 64 KiB of spaces (no sync: the replica's 400)");
  json_error(client(cluster.port())->Get("/healthz", {{"X-Pad", std::string(20 * 1024, 'p')}}), 400,
             "a 20 KiB header");
  // the one replica gone: nginx has none to ask
  const int replica = cluster.replica_port(1);
  ASSERT_EQ(::kill(cluster.pid_of("replica-1"), SIGKILL), 0);
  // (SIGKILL ends it at once; 10 s for the kernel to close its socket on a loaded machine)
  ASSERT_TRUE(test::wait_for([&] { return !test::listening(replica); }, 10.0));
  json_error(client(cluster.port())->Get("/api/v1/robots"), 502, "no replica up");
}

// started as `deploy/local-cluster.sh ... &` from a script, which gives it SIGINT ignored (and
// bash cannot trap a signal ignored from its start), it still stops on SIGINT, with all it started
TEST(Cluster, TheScriptStartedInTheBackgroundOfAScriptStopsOnSigint) {
  if (const auto why = test::missing_cluster_programs(); !why.empty()) GTEST_SKIP() << why;
  test::LocalCluster cluster(test_dir(), 1, kServeOptions, true);
  ASSERT_TRUE(cluster.started()) << cluster.output();
  std::vector<pid_t> pids;
  for (const std::string name : {"nats", "nginx", "replica-1"}) {
    pids.push_back(cluster.pid_of(name));
    ASSERT_GT(pids.back(), 0) << name;
  }
  ASSERT_EQ(::kill(cluster.script_pid(), SIGINT), 0);
  // each process stops within a second of its SIGTERM; the script gives each 10 s
  EXPECT_TRUE(test::wait_for([&] { return !cluster.running(); }, 40.0)) << cluster.output();
  EXPECT_TRUE(std::filesystem::is_empty(cluster.dir() / "pids"));
  for (const pid_t pid : pids) EXPECT_NE(::kill(pid, 0), 0) << pid << " still runs";
}

// the single server's figure (server_limits_test.cpp): with 1000 robots and then idle past the
// eviction, within 20 MiB of the resident memory with 10; here for a replica that posted them
// and for one that caught up with them from the stream
TEST(Cluster, AReplicasMemoryWith1000RobotsIsBounded) {
  if (const auto why = test::missing_cluster_programs(); !why.empty()) GTEST_SKIP() << why;
  const std::vector<std::string> options = {"--render-threads", "1", "--idle-evict", "4"};
  test::LocalCluster cluster(test_dir(), 1, options);
  ASSERT_TRUE(cluster.started()) << cluster.output();
  const pid_t pid = cluster.pid_of("replica-1");
  const int port = cluster.replica_port(1);
  const double stamp0 = test::unix_now() - 50.0;
  constexpr int kSyncs = 10;

  // each robot's syncs over a few connections, then its PSS state once (so each plans and reads
  // its learning window back from the stream)
  const auto post_and_view = [&](int target, int from, int to, bool post) {
    std::atomic<int> failed{0};
    std::vector<std::thread> threads;
    constexpr int kClients = 4;
    for (int p = 0; p < kClients; ++p)
      threads.emplace_back([&, p] {
        auto c = client(target);
        for (int k = 0; post && k < kSyncs; ++k)
          for (int i = from + p; i < to; i += kClients) {
            auto r = post_sync(*c, robot(i), stamp0 + 0.5 * k, k);
            if (!r || r->status != 200) ++failed;
          }
        for (int i = from + p; i < to; i += kClients) {
          auto r = c->Get(("/api/v1/robots/" + robot(i) + "/state").c_str());
          if (!r || r->status != 200) ++failed;
        }
      });
    for (auto& t : threads) t.join();
    return failed.load();
  };
  ASSERT_EQ(post_and_view(port, 0, 10, true), 0);
  std::this_thread::sleep_for(std::chrono::seconds(1));  // (still well before their eviction)
  const double rss_10 = test::rss_mib_of(pid);
  ASSERT_EQ(post_and_view(port, 10, 1000, true), 0);
  const double rss_1000 = test::rss_mib_of(pid);

  // one more replica, started now: 1000 robots from the stream
  Replica late("late", test::free_port(), cluster.nats_url(), options);
  ASSERT_TRUE(late.ready());
  EXPECT_EQ(newest_stamps(late.port()).size(), 1000u);
  ASSERT_EQ(post_and_view(late.port(), 0, 1000, false), 0);
  const double late_1000 = test::rss_mib_of(late.pid());

  // idle past the eviction (4 s, swept every second) and a heap trim (every 5 s)
  std::this_thread::sleep_for(std::chrono::seconds(12));
  const double rss_idle = test::rss_mib_of(pid), late_idle = test::rss_mib_of(late.pid());
  std::printf(
      "replica: RSS %.1f MiB with 10 robots, %.1f MiB with 1000, %.1f MiB once idle; the late "
      "one %.1f MiB with 1000, %.1f MiB once idle\n",
      rss_10, rss_1000, rss_idle, late_1000, late_idle);
#if defined(__SANITIZE_ADDRESS__)
  std::printf("(resident memory not checked under AddressSanitizer)\n");
#else
  EXPECT_LE(rss_idle, rss_10 + 20.0);   // the single server's figure
  EXPECT_LE(late_idle, rss_10 + 20.0);  // the same binary and world: the same base
  EXPECT_GT(rss_1000, rss_idle);        // there was something to give back
#endif
  // and an evicted robot comes back from the stream
  auto c = client(late.port());
  auto state = c->Get("/api/v1/robots/r500/state");
  ASSERT_TRUE(state);
  EXPECT_EQ(state->status, 200) << state->body;
  EXPECT_EQ(listed_stamps(late.port(), "r500").size(), static_cast<std::size_t>(kSyncs));
}

}  // namespace
}  // namespace pss
