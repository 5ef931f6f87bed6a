// The HTTP service on loopback, in-process: sync intake, state against `pss predict`, the bad
// request table, the sync token, persistence across a restart and UDP intake.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "gtest/gtest.h"
#include "office_fixture.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/pss_predictor.hpp"
#include "pss/predictor/world.hpp"
#include "pss/server/http_server.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/service.hpp"
#include "pss/server/udp_intake.hpp"

// after Eigen (see http_server.cpp)
#include <httplib.h>

namespace pss {
namespace {

// the robot clock the tests run at (the service's clock is fixed, so "now" is this)
constexpr double kNow = 1000.0;

std::string sync_body(double stamp, double x, double y = 0.0, double v = 0.4,
                      const std::string& extra = "") {
  std::ostringstream s;
  s.precision(17);
  s << R"({"stamp": )" << stamp << R"(, "pose": {"x": )" << x << R"(, "y": )" << y
    << R"(, "theta": 0.0}, "velocity": {"v": )" << v << R"(, "omega": 0.05}, )"
    << R"("goal": {"x": 20.0, "y": 0.0})" << extra << "}";
  return s.str();
}

class ServerTest : public test::OfficeTest {
 protected:
  void start(ServiceOptions options = {}) {
    if (!options.clock) options.clock = [] { return kNow; };
    metrics_ = std::make_unique<Metrics>();
    service_ = std::make_unique<Service>(*world_, *planner_, options, *metrics_);
    http_ = std::make_unique<HttpServer>(*service_, *metrics_, nullptr);
    port_ = http_->bind("127.0.0.1", 0);
    http_->start();
  }
  void stop() {
    if (http_) http_->stop();
    http_.reset();
    service_.reset();
  }
  void TearDown() override { stop(); }

  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(60, 0);
    return c;
  }
  httplib::Result post_sync(const std::string& robot, const std::string& body,
                            const std::string& token = "") const {
    httplib::Headers headers;
    if (!token.empty()) headers.emplace("Authorization", "Bearer " + token);
    return client().Post(("/api/v1/robots/" + robot + "/sync").c_str(), headers, body,
                         "application/json");
  }
  // four syncs of robot "rhino", posted and written to `log` as pss predict reads them
  void post_rhino_log(const std::filesystem::path& log) const {
    std::ofstream out(log);
    const double stamps[] = {100.0, 101.5, 103.25, 104.0};
    for (int i = 0; i < 4; ++i) {
      const std::string body = sync_body(stamps[i], 2.5 + 0.6 * i, 0.05 * i, 0.45,
                                         R"(, "robot": "rhino", "seq": )" + std::to_string(i));
      out << body << "\n";
      ASSERT_EQ(post_sync("rhino", body)->status, 200);
    }
  }
  nlohmann::json get_json(const std::string& path) const {
    auto r = client().Get(path.c_str());
    EXPECT_TRUE(r) << path;
    if (!r) return {};
    EXPECT_EQ(r->status, 200) << path << ": " << r->body;
    return nlohmann::json::parse(r->body);
  }

  std::unique_ptr<Metrics> metrics_;
  std::unique_ptr<Service> service_;
  std::unique_ptr<HttpServer> http_;
  int port_ = 0;
};

TEST_F(ServerTest, SyncThenStateAndRobots) {
  start();
  auto r = post_sync("rhino", sync_body(kNow - 2.0, 3.0));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(nlohmann::json::parse(r->body)["accepted"], true);

  const auto state = get_json("/api/v1/robots/rhino/state");  // default t: now
  EXPECT_EQ(state["t"].get<double>(), kNow);
  EXPECT_EQ(state["predictor"], "pss");
  EXPECT_EQ(state["since_sync"].get<double>(), 2.0);
  EXPECT_GT(state["x"].get<double>(), 3.0);  // it drove on towards its goal

  const auto ext = get_json("/api/v1/robots/rhino/state?predictor=extrapolation&t=999");
  EXPECT_EQ(ext["t"].get<double>(), 999.0);
  EXPECT_EQ(ext["predictor"], "extrapolation");

  const auto robots = get_json("/api/v1/robots");
  ASSERT_EQ(robots["robots"].size(), 1u);
  EXPECT_EQ(robots["robots"][0]["id"], "rhino");
  EXPECT_EQ(robots["robots"][0]["sync"]["stamp"].get<double>(), kNow - 2.0);

  EXPECT_EQ(get_json("/healthz")["status"], "ok");
  EXPECT_EQ(get_json("/api/v1/cameras")["cameras"].back()["name"], "onboard");
}

TEST_F(ServerTest, ARobotsPlanIsKeptInTheSyncsAndFollowed) {
  start();
  // driving east along the office's corridor, its plan 2 m on along it
  const std::string plan = R"(, "path": [{"x": 4.0, "y": 0.0}, {"x": 5.0, "y": 0.0}])";
  ASSERT_EQ(post_sync("rhino", sync_body(kNow - 2.0, 3.0, 0.0, 0.4, plan))->status, 200);
  const auto sync = get_json("/api/v1/robots")["robots"][0]["sync"];
  ASSERT_EQ(sync["path"].size(), 2u);
  EXPECT_EQ(sync["path"][1]["x"].get<double>(), 5.0);
  auto c = client();
  const auto syncs = c.Get("/api/v1/robots/rhino/syncs");
  ASSERT_TRUE(syncs);
  EXPECT_EQ(parse_sync(std::string_view(syncs->body)).path.size(), 2u);
  // followed: east, never beyond its end (its goal, 20 m on, lies beyond it: planned from there)
  EXPECT_GT(get_json("/api/v1/robots/rhino/state")["x"].get<double>(), 3.0);
}

TEST_F(ServerTest, StaleSyncsAreDroppedAndCounted) {
  start();
  ASSERT_EQ(post_sync("r", sync_body(10.0, 3.0))->status, 200);
  auto older = post_sync("r", sync_body(9.0, 3.0));
  EXPECT_EQ(older->status, 200);
  EXPECT_EQ(nlohmann::json::parse(older->body)["reason"], "older");
  auto dup = post_sync("r", sync_body(10.0, 3.5));
  EXPECT_EQ(nlohmann::json::parse(dup->body)["reason"], "duplicate");
  const auto robots = get_json("/api/v1/robots");
  EXPECT_EQ(robots["robots"][0]["dropped_older"], 1);
  EXPECT_EQ(robots["robots"][0]["dropped_duplicate"], 1);
  EXPECT_EQ(robots["robots"][0]["sync"]["pose"]["x"].get<double>(), 3.0);
  EXPECT_EQ(metrics_->syncs("http", SyncOutcome::accepted), 1u);
  EXPECT_EQ(metrics_->syncs("http", SyncOutcome::stale), 2u);
  const std::string text = metrics_->prometheus();
  EXPECT_NE(text.find("pss_syncs_total{transport=\"http\",outcome=\"stale\"} 2"),
            std::string::npos);
  EXPECT_NE(text.find("pss_http_request_seconds_bucket{route=\"/api/v1/robots/{id}/sync\""),
            std::string::npos);
}

TEST_F(ServerTest, TinyVelocitiesAreZeroInReplies) {
  start();
  // a sync turning at -8.7e-181 rad/s, asked at its own stamp: the reply says 0
  ASSERT_EQ(post_sync("r", R"({"stamp": 10, "pose": {"x": 3, "y": 0, "theta": 0},
                              "velocity": {"v": 1e-300, "omega": -8.7e-181}})")
                ->status,
            200);
  const auto state = get_json("/api/v1/robots/r/state?t=10&predictor=extrapolation");
  EXPECT_EQ(state["omega"].get<double>(), 0.0);
  EXPECT_EQ(state["v"].get<double>(), 0.0);
  EXPECT_FALSE(std::signbit(state["omega"].get<double>()));
}

TEST_F(ServerTest, SilentRobotWithoutTimeIsClamped) {
  start();
  ASSERT_EQ(post_sync("old", sync_body(kNow - 5000.0, 3.0, 0.0, 0.0))->status, 200);
  const auto state = get_json("/api/v1/robots/old/state");
  EXPECT_EQ(state["clamped"], true);
  EXPECT_EQ(state["t"].get<double>(), kNow - 5000.0 + 3600.0);
  EXPECT_EQ(state["requested_t"].get<double>(), kNow);
  auto given = client().Get("/api/v1/robots/old/state?t=1000");
  EXPECT_EQ(given->status, 400) << given->body;
}

// The server's answer equals `pss predict` on the log of the same syncs, at several forward
// times (the session's rollout continues between them).
// runs `command`, its stdout in `output`; the exit status
int run_command(const std::string& command, std::string& output) {
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return -1;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) output += buf;
  return pclose(pipe);
}

TEST_F(ServerTest, StateEqualsPssPredictOnTheSameLog) {
  start();
  const auto log = test::output_dir() / "server_predict_syncs.jsonl";
  post_rhino_log(log);
  for (const std::string predictor : {"pss", "extrapolation"}) {
    const std::string command = std::string(PSS_BINARY) + " predict --world " +
                                test::office_manifest().string() + " --syncs " + log.string() +
                                " --times 104:110:1.5 --predictor " + predictor;
    std::string output;
    ASSERT_EQ(run_command(command, output), 0) << command;
    std::istringstream lines(output);
    std::string line;
    int n = 0;
    while (std::getline(lines, line)) {
      const auto expected = nlohmann::json::parse(line);
      std::ostringstream t;
      t.precision(17);
      t << expected["t"].get<double>();
      const auto got =
          get_json("/api/v1/robots/rhino/state?predictor=" + predictor + "&t=" + t.str());
      // the same code on the same messages: equal to the last bit (JSON doubles round-trip)
      for (const char* field : {"t", "x", "y", "theta", "v", "omega", "since_sync"})
        EXPECT_EQ(got[field].get<double>(), expected[field].get<double>())
            << predictor << " " << field << " at t=" << t.str();
      EXPECT_EQ(got["predictor"], predictor);
      ++n;
    }
    EXPECT_EQ(n, 5);
  }
}

// state?spread=1 adds PSS's spread, the same as `pss predict --spread` on the same log, also
// when the robot was asked without it first (the ensemble is made on the first request that
// wants it); without the switch, and for extrapolation, there is none.
TEST_F(ServerTest, StateWithSpreadEqualsPssPredictSpread) {
  start();
  const auto log = test::output_dir() / "server_spread_syncs.jsonl";
  post_rhino_log(log);
  const auto plain = get_json("/api/v1/robots/rhino/state?t=105");
  EXPECT_FALSE(plain.contains("spread"));
  const std::string command = std::string(PSS_BINARY) + " predict --world " +
                              test::office_manifest().string() + " --syncs " + log.string() +
                              " --times 104:110:1.5 --spread";
  std::string output;
  ASSERT_EQ(run_command(command, output), 0) << command;
  std::istringstream lines(output);
  int n = 0;
  for (std::string line; std::getline(lines, line); ++n) {
    const auto expected = nlohmann::json::parse(line);
    std::ostringstream t;
    t.precision(17);
    t << expected["t"].get<double>();
    const auto got = get_json("/api/v1/robots/rhino/state?spread=1&t=" + t.str());
    ASSERT_TRUE(got.contains("spread")) << got.dump();
    // the same code on the same messages: equal to the last bit (JSON doubles round-trip)
    for (const char* field : {"x", "y", "theta", "spread"})
      EXPECT_EQ(got[field].get<double>(), expected[field].get<double>())
          << field << " at t=" << t.str();
  }
  EXPECT_EQ(n, 5);
  // the spread grows with the time since the sync, from the floor up
  const double near = get_json("/api/v1/robots/rhino/state?spread=true&t=104.5")["spread"];
  const double far = get_json("/api/v1/robots/rhino/state?spread=true&t=112")["spread"];
  EXPECT_GT(far, near);
  // asked again without it: the prediction is the same, with no spread
  const auto again = get_json("/api/v1/robots/rhino/state?t=105&spread=0");
  EXPECT_FALSE(again.contains("spread"));
  EXPECT_EQ(again["x"].get<double>(), plain["x"].get<double>());
  EXPECT_FALSE(get_json("/api/v1/robots/rhino/state?predictor=extrapolation&spread=1&t=105")
                   .contains("spread"));
  auto bad = client().Get("/api/v1/robots/rhino/state?spread=yes");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  EXPECT_NE(bad->body.find("spread"), std::string::npos) << bad->body;
}

// A long stream of syncs with goals, speeds and turn rates that change: a new goal every 40
// syncs, taken while the robot is slow (so every goal is a stop).
std::vector<std::string> long_stream(double first_stamp, double x0, int n) {
  std::vector<std::string> out;
  for (int i = 0; i < n; ++i) {
    std::ostringstream s;
    s.precision(17);
    const double v = i % 40 == 0 ? 0.02 : 0.2 + 0.002 * (i % 97);
    s << R"({"stamp": )" << first_stamp + 0.5 * i << R"(, "pose": {"x": )" << x0 + 0.01 * (i % 200)
      << R"(, "y": )" << 0.01 * (i % 7) << R"(, "theta": 0.0}, "velocity": {"v": )" << v
      << R"(, "omega": )" << 0.01 * (i % 5) << R"(}, "goal": {"x": )" << 12.0 + 2.0 * ((i / 40) % 4)
      << R"(, "y": )" << ((i / 40) % 2 == 0 ? 0.3 : -0.3) << "}}";
    out.push_back(s.str());
  }
  return out;
}

// Only live_predictors robots keep their PSS rollout; another rebuilds it from the last
// learning_window() syncs, planning once, and answers exactly as the one that took every sync.
TEST_F(ServerTest, EvictedPredictorsAnswerTheSame) {
  ServiceOptions options;
  options.live_predictors = 1;
  start(options);
  const std::size_t window = service_->learning_window();
  const int n = static_cast<int>(window) + 150;
  const auto a = long_stream(10.0, 3.0, n), b = long_stream(10.0, 6.0, 3);
  // a's predictor takes every sync as it comes (a state after each), b's few
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(post_sync("a", a[static_cast<std::size_t>(i)])->status, 200);
    get_json("/api/v1/robots/a/state?t=" + std::to_string(10.0 + 0.5 * i + 0.25));
  }
  for (const auto& body : b) ASSERT_EQ(post_sync("b", body)->status, 200);
  const double t = 10.0 + 0.5 * (n - 1) + 7.5;
  const auto first = get_json("/api/v1/robots/a/state?t=" + std::to_string(t));
  get_json("/api/v1/robots/b/state?t=" + std::to_string(t));  // evicts a's predictor
  // rebuilt: one plan for the newest sync, not one per sync
  const auto before = planner_->cache_stats();
  const auto again = get_json("/api/v1/robots/a/state?t=" + std::to_string(t));
  const auto after = planner_->cache_stats();
  EXPECT_EQ(after.hits + after.misses, before.hits + before.misses + 1);
  for (const char* field : {"x", "y", "theta", "v", "omega"})
    EXPECT_EQ(again[field].get<double>(), first[field].get<double>()) << field;  // bit for bit
  EXPECT_GT(first["x"].get<double>(), 3.0 + 0.01 * ((n - 1) % 200));             // it drove on
}

// The same with the spread: the rebuilt predictor takes over what the evicted one's calibration
// learned, so it plans once, as without the spread, and answers the same spread bit for bit.
TEST_F(ServerTest, EvictedPredictorsKeepTheSpreadsCalibration) {
  ServiceOptions options;
  options.live_predictors = 1;
  start(options);
  const int n = 120;
  const auto a = long_stream(10.0, 3.0, n), b = long_stream(10.0, 6.0, 3);
  for (int i = 0; i < n; ++i) {
    ASSERT_EQ(post_sync("a", a[static_cast<std::size_t>(i)])->status, 200);
    get_json("/api/v1/robots/a/state?spread=1&t=" + std::to_string(10.0 + 0.5 * i + 0.25));
  }
  for (const auto& body : b) ASSERT_EQ(post_sync("b", body)->status, 200);
  const double t = 10.0 + 0.5 * (n - 1) + 7.5;
  const std::string query = "/api/v1/robots/a/state?spread=1&t=" + std::to_string(t);
  const auto first = get_json(query);
  get_json("/api/v1/robots/b/state?t=" + std::to_string(t));  // evicts a's predictor
  const auto before = planner_->cache_stats();
  const auto again = get_json(query);
  const auto after = planner_->cache_stats();
  // the newest sync's plan looked up by the predictor and each member of its ensemble, and no
  // pair replayed (that would be 9 more for each)
  const auto members = static_cast<std::size_t>(PssParams{}.ensemble);
  EXPECT_EQ(after.hits + after.misses, before.hits + before.misses + 1 + members);
  for (const char* field : {"x", "y", "spread"})
    EXPECT_EQ(again[field].get<double>(), first[field].get<double>()) << field;
}

// A robot whose viewers fell behind by more syncs than the window is rebuilt from the window,
// and answers as a fresh rebuild does.
TEST_F(ServerTest, CatchingUpPlansTheRolloutOnceAndTheLookAheadsShadowsPerSync) {
  start();
  const auto a = long_stream(10.0, 3.0, 60);
  ASSERT_EQ(post_sync("a", a[0])->status, 200);
  get_json("/api/v1/robots/a/state?t=10.5");
  for (std::size_t i = 1; i < a.size(); ++i) ASSERT_EQ(post_sync("a", a[i])->status, 200);
  const auto before = planner_->cache_stats();
  get_json("/api/v1/robots/a/state?t=45");
  const auto after = planner_->cache_stats();
  // 59 syncs caught up: the rollout plans once, from the newest; the look-ahead's shadow
  // rollouts start from each of the 59, as they must to learn from them: one per look-ahead
  // candidate trusting the goal, and the one trusting it while headed (the one trusting none
  // plans nothing)
  const std::size_t shadows = PssParams{}.lookahead_candidates.size() + 1;
  EXPECT_EQ(after.hits + after.misses, before.hits + before.misses + 1 + 59 * shadows);
}

struct BadRequest {
  std::string method, path, content_type, body;
  int status;
};

TEST_F(ServerTest, BadRequestsGetTheirStatusAndTheServerKeepsServing) {
  const auto dir = test::output_dir() / "server_bad_requests";
  std::filesystem::remove_all(dir);
  ServiceOptions options;
  options.data_dir = dir / "data";
  start(options);
  ASSERT_EQ(post_sync("good", sync_body(100.0, 3.0))->status, 200);
  const std::string sync = "/api/v1/robots/good/sync";
  const std::string json = "application/json";
  const std::string big(70 * 1024, ' ');
  // a plan of 1001 points, one too many (about 30 KB: within the body limit)
  std::string plan = R"(, "path": [)";
  for (int i = 0; i <= 1000; ++i)
    plan += (i ? ",{\"x\": " : "{\"x\": ") + std::to_string(i % 20) + ", \"y\": 0}";
  plan += "]";
  const std::vector<BadRequest> table = {
      {"POST", sync, json, sync_body(101, 3.0, 0.0, 0.4, plan), 400},
      {"POST", sync, json, sync_body(101, 3.0, 0.0, 0.4, R"(, "path": {"x": 1, "y": 0})"), 400},
      {"POST", sync, json, sync_body(101, 3.0, 0.0, 0.4, R"(, "path": [{"x": 1, "y": "NaN"}])"),
       400},
      {"POST", sync, json, sync_body(101, 3.0, 0.0, 0.4, R"(, "path": [{"x": 1}])"), 400},
      {"POST", sync, json, "{not json", 400},
      {"POST", sync, json, R"({"stamp": NaN, "pose": {"x": 1, "y": 0, "theta": 0}})", 400},
      {"POST", sync, json, sync_body(101, 3.0).replace(10, 3, "\"abc\""), 400},
      {"POST", sync, json,
       R"({"pose": {"x": 3, "y": 0, "theta": 0}, "velocity": {"v": 0, "omega": 0}})", 400},
      {"POST", sync, json, R"({"stamp": 101, "pose": {"x": 3, "y": 0, "theta": 0}})", 400},
      {"POST", sync, json,
       R"({"stamp": 101, "pose": {"x": "3", "y": 0, "theta": 0}, "velocity": {"v": 0, "omega": 0}})",
       400},
      {"POST", sync, json, sync_body(101, 1e300), 400},
      {"POST", sync, json, sync_body(101, 3.0, 1e9), 400},
      {"POST", sync, json, sync_body(101, 3.0, 0.0, 1e6), 400},
      {"POST", sync, json,
       sync_body(101, 3.0, 0.0, 0.4, R"(, "acceleration": {"v": 1e3, "omega": 0})"), 400},
      {"POST", sync, json,
       R"({"stamp": 101, "pose": {"x": 3, "y": 0, "theta": 0}, "velocity": {"v": 0, "omega": 1e5}})",
       400},
      {"POST", sync, json,
       R"({"stamp": 1e999, "pose": {"x": 3, "y": 0, "theta": 0}, "velocity": {"v": 0, "omega": 0}})",
       400},
      {"POST", sync, json,
       R"({"stamp": 101, "pose": {"x": 3, "y": 0, "theta": 0}, "velocity": {"v": 0, "omega": 0}, "goal": {"x": 1e7, "y": 0}})",
       400},
      {"POST", sync, json, "[1, 2, 3]", 400},
      {"POST", sync, json, sync_body(101, 3.0, 0.0, 0.4, R"(, "robot": "other")"), 400},
      {"POST", "/api/v1/robots/bad.id/sync", json, sync_body(101, 3.0), 400},
      {"POST", "/api/v1/robots/" + std::string(65, 'a') + "/sync", json, sync_body(101, 3.0), 400},
      {"POST", "/api/v1/robots/%2e%2e/sync", json, sync_body(101, 3.0), 400},
      // ids with slashes, as they come or encoded, and none: bad ids, not unknown routes
      {"POST", "/api/v1/robots/a%2fb/sync", json, sync_body(101, 3.0), 400},
      {"POST", "/api/v1/robots/a/b/sync", json, sync_body(101, 3.0), 400},
      {"POST", "/api/v1/robots//sync", json, sync_body(101, 3.0), 400},
      {"POST", "/api/v1/robots/..%2f..%2fetc/sync", json, sync_body(101, 3.0), 400},
      {"GET", "/api/v1/robots/a/b/state", "", "", 400},
      {"GET", "/api/v1/robots/a%2Fb/syncs", "", "", 400},
      {"GET", "/api/v1/robots/a/b/frame.png", "", "", 400},
      {"GET", "/api/v1/robots/a/b/frame.jpg", "", "", 400},
      {"GET", "/api/v1/robots/a/b/stream.mjpeg", "", "", 400},
      {"GET", "/stream?topic=a/b", "", "", 400},
      {"POST", "/api/v1/robots/x%20y/sync", json, sync_body(101, 3.0), 400},
      {"POST", sync, json, big, 413},
      {"POST", sync, "text/plain", sync_body(101, 3.0), 415},
      {"POST", sync, "", sync_body(101, 3.0), 415},
      {"GET", sync, "", "", 405},
      {"DELETE", "/api/v1/robots", "", "", 405},
      {"PUT", "/api/v1/robots/good/state", json, "{}", 405},
      {"GET", "/api/v1/robots/nobody/state", "", "", 404},
      {"GET", "/api/v1/robots/bad.id/state", "", "", 400},
      {"GET", "/api/v1/robots/good/state?t=abc", "", "", 400},
      {"GET", "/api/v1/robots/good/state?t=nan", "", "", 400},
      {"GET", "/api/v1/robots/good/state?t=inf", "", "", 400},
      {"GET", "/api/v1/robots/good/state?t=1e308", "", "", 400},
      {"GET", "/api/v1/robots/good/state?t=3701", "", "", 400},
      {"GET", "/api/v1/robots/good/state?t=", "", "", 400},
      {"GET", "/api/v1/robots/good/state?predictor=both", "", "", 400},
      {"GET", "/api/v1/robots/good/state?predictor=oracle", "", "", 400},
      {"GET", "/api/v1/robots/good/syncs?from=5&to=1", "", "", 400},
      {"GET", "/api/v1/robots/good/syncs?from=abc", "", "", 400},
      {"GET", "/api/v1/robots/good/syncs?limit=0", "", "", 400},
      {"GET", "/api/v1/robots/good/syncs?limit=100001", "", "", 400},
      {"GET", "/api/v1/robots/good/syncs?limit=2.5", "", "", 400},
      {"POST", sync, json, sync_body(kNow + 61.0, 3.0), 400},  // beyond --max-future
      {"GET", "/api/v1/robots/nobody/syncs", "", "", 404},
      {"GET", "/api/v1/robots/good/frame.png?width=100000", "", "", 400},
      {"GET", "/api/v1/robots/good/frame.png?width=0", "", "", 400},
      {"GET", "/api/v1/robots/good/frame.png?height=-5", "", "", 400},
      {"GET", "/api/v1/robots/good/frame.png?width=1.5", "", "", 400},
      {"GET", "/api/v1/robots/good/frame.png?width=1921", "", "", 400},
      {"GET", "/api/v1/robots/good/frame.png?camera=nope", "", "", 400},
      {"GET", "/api/v1/robots/good/frame.png?predictor=x", "", "", 400},
      {"GET", "/api/v1/robots/nobody/frame.png", "", "", 404},
      {"GET", "/no/such/page", "", "", 404},
      {"GET", "/../../etc/passwd", "", "", 404},
  };
  ASSERT_GE(table.size(), 25u);
  for (const auto& b : table) {
    httplib::Headers headers;
    if (!b.content_type.empty()) headers.emplace("Content-Type", b.content_type);
    httplib::Request req;
    req.method = b.method;
    req.path = b.path;
    req.headers = headers;
    req.body = b.body;
    auto c = client();
    auto r = c.send(req);
    ASSERT_TRUE(r) << b.method << " " << b.path;
    EXPECT_EQ(r->status, b.status) << b.method << " " << b.path.substr(0, 80) << " "
                                   << b.body.substr(0, 120) << " -> " << r->body;
    const auto error = nlohmann::json::parse(r->body, nullptr, false);
    EXPECT_TRUE(error.is_object() && error.contains("error") && error["error"].is_string())
        << b.method << " " << b.path.substr(0, 80) << ": " << r->body.substr(0, 200);
    // still serving
    auto health = client().Get("/healthz");
    ASSERT_TRUE(health);
    EXPECT_EQ(health->status, 200);
  }
  // the newest sync is untouched and nothing but its log was written
  EXPECT_EQ(get_json("/api/v1/robots")["robots"][0]["sync"]["stamp"].get<double>(), 100.0);
  std::vector<std::string> written;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) written.push_back(std::filesystem::relative(e.path(), dir).string());
  EXPECT_EQ(written, std::vector<std::string>{"data/robots/good.jsonl"});
  EXPECT_GE(metrics_->syncs("http", SyncOutcome::refused), 16u);
}

TEST_F(ServerTest, SyncTokenGuardsSyncsButNotViewing) {
  ServiceOptions options;
  options.sync_token = "s3cret";
  start(options);
  EXPECT_EQ(post_sync("r", sync_body(10, 3.0))->status, 401);
  EXPECT_EQ(post_sync("r", sync_body(10, 3.0), "wrong")->status, 401);
  EXPECT_EQ(post_sync("r", sync_body(10, 3.0), "s3cret!")->status, 401);
  auto ok = post_sync("r", sync_body(10, 3.0), "s3cret");
  EXPECT_EQ(ok->status, 200) << ok->body;
  EXPECT_EQ(get_json("/api/v1/robots")["robots"].size(), 1u);
}

TEST_F(ServerTest, RestartKeepsTheSyncs) {
  const auto dir = test::output_dir() / "server_restart";
  std::filesystem::remove_all(dir);
  ServiceOptions options;
  options.data_dir = dir;
  start(options);
  for (int i = 0; i < 3; ++i) ASSERT_EQ(post_sync("a", sync_body(10 + i, 3.0 + i))->status, 200);
  ASSERT_EQ(post_sync("b", sync_body(50, 5.0))->status, 200);
  ASSERT_EQ(post_sync("a", sync_body(11.5, 3.0))->status, 200);  // older: not logged
  const auto before = get_json("/api/v1/robots/a/state?t=14");
  stop();

  start(options);
  const auto robots = get_json("/api/v1/robots");
  ASSERT_EQ(robots["robots"].size(), 2u);
  EXPECT_EQ(robots["robots"][0]["id"], "a");
  EXPECT_EQ(robots["robots"][0]["sync"]["stamp"].get<double>(), 12.0);
  EXPECT_EQ(robots["robots"][1]["sync"]["stamp"].get<double>(), 50.0);
  const auto after = get_json("/api/v1/robots/a/state?t=14");
  EXPECT_EQ(after["x"].get<double>(), before["x"].get<double>());  // the same stream replayed

  auto log = client().Get("/api/v1/robots/a/syncs?from=10.5");
  ASSERT_TRUE(log);
  EXPECT_EQ(log->get_header_value("Content-Type"), "application/x-ndjson");
  std::istringstream in(log->body);
  const auto messages = read_sync_log(in, "syncs");
  ASSERT_EQ(messages.size(), 2u);
  EXPECT_EQ(messages[0].stamp, 11.0);
  EXPECT_EQ(messages[1].stamp, 12.0);
  EXPECT_EQ(messages[1].robot, "a");
}

TEST_F(ServerTest, UdpSyncsAreTakenAndBadDatagramsCounted) {
  ServiceOptions options;
  options.sync_token = "tok";
  start(options);
  UdpIntake udp(*service_, *metrics_, "127.0.0.1", 0);
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(udp.port()));
  ::inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
  const auto send = [&](const std::string& d) {
    ::sendto(fd, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  };
  send("garbage");
  send(sync_body(10, 3.0, 0.0, 0.4, R"(, "robot": "u1")"));                    // no token
  send(sync_body(10, 3.0, 0.0, 0.4, R"(, "token": "tok")"));                   // no robot
  send(sync_body(10, 3.0, 0.0, 0.4, R"(, "robot": "../x", "token": "tok")"));  // bad id
  send(sync_body(10, 3.0, 0.0, 0.4, R"(, "robot": "u1", "token": "tok")"));
  send(sync_body(9, 3.0, 0.0, 0.4, R"(, "robot": "u1", "token": "tok")"));  // older
  ::close(fd);
  // UDP is asynchronous: wait (up to 5 s) until all six have been read
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (metrics_->bad_datagrams() + metrics_->syncs("udp", SyncOutcome::accepted) +
                 metrics_->syncs("udp", SyncOutcome::stale) <
             6 &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_EQ(metrics_->bad_datagrams(), 4u);
  EXPECT_EQ(metrics_->syncs("udp", SyncOutcome::refused), 4u);
  EXPECT_EQ(metrics_->syncs("udp", SyncOutcome::accepted), 1u);
  EXPECT_EQ(metrics_->syncs("udp", SyncOutcome::stale), 1u);
  const auto robots = get_json("/api/v1/robots");
  ASSERT_EQ(robots["robots"].size(), 1u);
  EXPECT_EQ(robots["robots"][0]["id"], "u1");
}

TEST(ServerRoutes, MetricsLabelsAreRoutePatterns) {
  EXPECT_EQ(HttpServer::route_of("/api/v1/robots/abc/state"), "/api/v1/robots/{id}/state");
  EXPECT_EQ(HttpServer::route_of("/api/v1/robots"), "/api/v1/robots");
  EXPECT_EQ(HttpServer::route_of("/api/v1/robots/a/b/c"), "other");
  EXPECT_EQ(HttpServer::route_of("/"), "/");
  EXPECT_EQ(HttpServer::route_of("/metrics"), "/metrics");
}

}  // namespace
}  // namespace pss
