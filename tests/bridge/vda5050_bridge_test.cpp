// `pss bridge vda5050` end to end: a private mosquitto broker, `pss serve` and the bridge as
// separate processes; two AGVs' state messages published with mosquitto_pub become two robots
// with the right pose, speed and goal; unfit states are counted and skipped; the bridge finds
// the broker again after it restarts; an empty --sync-token is none; the sample state, sent by
// its script, is a robot that has just sent. Skipped (with a message) where mosquitto is not
// installed.
#include <cstdio>

#include "bridge/processes.hpp"
#include "gtest/gtest.h"

namespace pss {
namespace {

using nlohmann::json;

class Vda5050BridgeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::on_path("mosquitto") || !test::on_path("mosquitto_pub"))
      GTEST_SKIP() << "mosquitto or mosquitto_pub not installed (scripts/setup.sh installs them)";
    broker_port_ = test::free_port();
    start_broker();
    server_port_ = test::free_port();
    server_ =
        test::start_serve("vda_serve", server_port_,
                          {"--world", test::office_manifest().string(), "--sync-token", "tok"});
    ASSERT_TRUE(server_->running()) << server_->err();
    ASSERT_NO_FATAL_FAILURE(start_bridge(
        "vda_bridge",
        {"--server", "http://127.0.0.1:" + std::to_string(server_port_), "--sync-token", "tok"}));
  }

  // `pss bridge vda5050` on the test's broker with `options` (where to send, the token), as
  // bridge_; back when it is connected and subscribed (a status line says so)
  void start_bridge(const std::string& name, const std::vector<std::string>& options) {
    std::vector<std::string> argv = {PSS_BINARY,
                                     "bridge",
                                     "vda5050",
                                     "--mqtt",
                                     "mqtt://127.0.0.1:" + std::to_string(broker_port_),
                                     "--status-every",
                                     "0.1"};
    argv.insert(argv.end(), options.begin(), options.end());
    bridge_ = std::make_unique<test::Process>(name, argv);
    ASSERT_TRUE(test::wait_for([&] { return status().value("broker_connected", false); }, 30.0))
        << bridge_->err();
  }

  void start_broker() {
    const std::string conf = test::write_file(
        "mosquitto_" + std::to_string(broker_port_) + ".conf",
        "listener " + std::to_string(broker_port_) + " 127.0.0.1\nallow_anonymous true\n");
    broker_ = std::make_unique<test::Process>("mosquitto",
                                              std::vector<std::string>{"mosquitto", "-c", conf});
    ASSERT_TRUE(test::wait_for([&] { return test::listening(broker_port_); }, 20.0))
        << broker_->err();
  }

  json status() const { return test::last_event(bridge_->out(), "status"); }

  // publishes one payload on the state topic of an AGV
  void publish(const std::string& manufacturer, const std::string& serial,
               const std::string& payload) {
    // a file of this test process (tests of the suite run side by side)
    const std::string file =
        test::write_file("vda_payload." + std::to_string(::getpid()) + ".json", payload);
    const std::string topic = "uagv/v2/" + manufacturer + "/" + serial + "/state";
    const std::string command = "mosquitto_pub -h 127.0.0.1 -p " + std::to_string(broker_port_) +
                                " -t '" + topic + "' -f '" + file + "'";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
  }

  // waits until the bridge has received `n` states and nothing waits to be sent
  bool settled(std::uint64_t n) const {
    return test::wait_for(
        [&] {
          const json s = status();
          return s.value("received", 0u) >= n && s.contains("sender") &&
                 s["sender"].value("pending", 1u) == 0;
        },
        30.0);
  }

  int broker_port_ = 0, server_port_ = 0;
  std::unique_ptr<test::Process> broker_, server_, bridge_;
};

// an ISO 8601 UTC time with milliseconds
std::string iso8601(double unix_seconds) {
  const auto whole = static_cast<std::time_t>(unix_seconds);
  std::tm tm{};
  gmtime_r(&whole, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[80];
  std::snprintf(
      out, sizeof out, "%s.%03dZ", buf,
      static_cast<int>((unix_seconds - static_cast<double>(whole)) * 1000.0 + 0.5) % 1000);
  return out;
}

json agv_state(const std::string& manufacturer, const std::string& serial, double stamp, double x,
               double y, double theta, double vx, double omega, double gx, double gy) {
  return {
      {"headerId", 1},
      {"timestamp", iso8601(stamp)},
      {"version", "2.0.0"},
      {"manufacturer", manufacturer},
      {"serialNumber", serial},
      {"orderId", "o"},
      {"orderUpdateId", 0},
      {"lastNodeId", "n0"},
      {"lastNodeSequenceId", 0},
      {"driving", true},
      {"nodeStates",
       {{{"nodeId", "n1"}, {"sequenceId", 2}, {"released", true}},
        {{"nodeId", "n2"},
         {"sequenceId", 4},
         {"released", true},
         {"nodePosition", {{"x", gx}, {"y", gy}, {"mapId", "office"}}}}}},
      {"edgeStates", json::array()},
      {"agvPosition",
       {{"x", x}, {"y", y}, {"theta", theta}, {"mapId", "office"}, {"positionInitialized", true}}},
      {"velocity", {{"vx", vx}, {"vy", 0.0}, {"omega", omega}}}};
}

TEST_F(Vda5050BridgeTest, TwoAgvsBecomeTwoRobotsAndUnfitStatesAreSkipped) {
  // whole milliseconds, so that the stamp the server keeps is the one written here
  const double stamp = std::floor(test::unix_now() * 1000.0) / 1000.0 - 1.0;
  publish("acme", "agv-1",
          agv_state("acme", "agv-1", stamp, 3.0, 2.0, 0.5, 0.3, 0.05, 8.0, 2.5).dump());
  publish("Beta Corp", "B 2",
          agv_state("Beta Corp", "B 2", stamp, 5.0, 5.5, -1.0, 0.0, 0.2, 1.5, 1.5).dump());

  // unfit: each skipped with its reason
  json no_position = agv_state("acme", "agv-3", stamp, 1, 1, 0, 0, 0, 2, 2);
  no_position.erase("agvPosition");
  json not_initialized = agv_state("acme", "agv-3", stamp, 1, 1, 0, 0, 0, 2, 2);
  not_initialized["agvPosition"]["positionInitialized"] = false;
  json bad_time = agv_state("acme", "agv-3", stamp, 1, 1, 0, 0, 0, 2, 2);
  bad_time["timestamp"] = "2024-13-45 25:61";
  json wrong_type = agv_state("acme", "agv-3", stamp, 1, 1, 0, 0, 0, 2, 2);
  wrong_type["agvPosition"]["x"] = "one";
  const std::string truncated = agv_state("acme", "agv-3", stamp, 1, 1, 0, 0, 0, 2, 2).dump();
  publish("acme", "agv-3", no_position.dump());
  publish("acme", "agv-3", not_initialized.dump());
  publish("acme", "agv-3", bad_time.dump());
  publish("acme", "agv-3", wrong_type.dump());
  publish("acme", "agv-3", truncated.substr(0, truncated.size() / 2));
  ASSERT_TRUE(settled(7)) << bridge_->out() << bridge_->err();

  // the counters
  const json s = status();
  EXPECT_EQ(s["received"], 7);
  EXPECT_EQ(s["robots"], 2);
  EXPECT_EQ(s["skipped_total"], 5);
  EXPECT_EQ(s["skipped"]["no_position"], 1);
  EXPECT_EQ(s["skipped"]["position_not_initialized"], 1);
  EXPECT_EQ(s["skipped"]["bad_timestamp"], 1);
  EXPECT_EQ(s["skipped"]["bad_field"], 1);
  EXPECT_EQ(s["skipped"]["malformed_json"], 1);
  EXPECT_EQ(s["sender"]["accepted"], 2);
  EXPECT_EQ(s["sender"]["failed"], 0);
  // and the reasons, on stderr
  EXPECT_NE(bridge_->err().find("no_position"), std::string::npos) << bridge_->err();

  // the server's robots: both, with the pose, speed and goal of their states
  const json a = test::robot_entry(server_port_, "acme-agv-1");
  ASSERT_FALSE(a.is_null());
  EXPECT_DOUBLE_EQ(a["sync"]["stamp"].get<double>(), stamp);
  EXPECT_DOUBLE_EQ(a["sync"]["pose"]["x"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(a["sync"]["pose"]["y"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(a["sync"]["pose"]["theta"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(a["sync"]["velocity"]["v"].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(a["sync"]["velocity"]["omega"].get<double>(), 0.05);
  EXPECT_DOUBLE_EQ(a["sync"]["goal"]["x"].get<double>(), 8.0);
  EXPECT_DOUBLE_EQ(a["sync"]["goal"]["y"].get<double>(), 2.5);
  const json b = test::robot_entry(server_port_, "Beta_Corp-B_2");
  ASSERT_FALSE(b.is_null());
  EXPECT_DOUBLE_EQ(b["sync"]["pose"]["x"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(b["sync"]["velocity"]["omega"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(b["sync"]["goal"]["x"].get<double>(), 1.5);
  EXPECT_TRUE(test::robot_entry(server_port_, "acme-agv-3").is_null());

  // the predicted state at the sync's stamp is the sync's
  char query[128];
  std::snprintf(query, sizeof query, "/api/v1/robots/acme-agv-1/state?t=%.17g", stamp);
  const auto state = test::get_json(server_port_, query);
  ASSERT_TRUE(state);
  // the prediction at the stamp itself is the message's pose, up to the doubles' rounding
  EXPECT_NEAR((*state)["x"].get<double>(), 3.0, 1e-9);
  EXPECT_NEAR((*state)["y"].get<double>(), 2.0, 1e-9);
  EXPECT_NEAR((*state)["v"].get<double>(), 0.3, 1e-9);
}

TEST_F(Vda5050BridgeTest, FindsTheBrokerAgainAfterItRestarts) {
  const double stamp = std::floor(test::unix_now()) - 2.0;
  publish("acme", "agv-1", agv_state("acme", "agv-1", stamp, 3, 2, 0, 0, 0, 8, 2).dump());
  ASSERT_TRUE(settled(1)) << bridge_->err();
  broker_->stop(SIGKILL);
  ASSERT_TRUE(test::wait_for([&] { return !status().value("broker_connected", true); }, 10.0));
  start_broker();
  // the client's reconnect backoff starts at 1 s and doubles; 30 s is several tries
  ASSERT_TRUE(test::wait_for([&] { return status().value("broker_connected", false); }, 30.0))
      << bridge_->err();
  publish("acme", "agv-1", agv_state("acme", "agv-1", stamp + 1.0, 4, 2, 0, 0, 0, 8, 2).dump());
  ASSERT_TRUE(settled(2)) << bridge_->err();
  const json a = test::robot_entry(server_port_, "acme-agv-1");
  EXPECT_DOUBLE_EQ(a["sync"]["pose"]["x"].get<double>(), 4.0);
  EXPECT_NE(bridge_->err().find("reconnected to broker"), std::string::npos) << bridge_->err();
}

TEST_F(Vda5050BridgeTest, KeepsGoingWhileTheServerIsDown) {
  const double stamp = std::floor(test::unix_now()) - 3.0;
  server_->stop(SIGKILL);
  publish("acme", "agv-1", agv_state("acme", "agv-1", stamp, 3, 2, 0, 0, 0, 8, 2).dump());
  publish("acme", "agv-1", agv_state("acme", "agv-1", stamp + 1.0, 3.5, 2, 0, 0, 0, 8, 2).dump());
  ASSERT_TRUE(test::wait_for([&] { return status()["sender"].value("failed", 0u) > 0; }, 20.0));
  EXPECT_FALSE(status()["sender"]["server_reachable"].get<bool>());
  server_ = test::start_serve("vda_serve_again", server_port_,
                              {"--world", test::office_manifest().string(), "--sync-token", "tok"});
  ASSERT_TRUE(settled(2)) << bridge_->err();
  // the newest state reached the server; the one before it was replaced while waiting
  const json a = test::robot_entry(server_port_, "acme-agv-1");
  ASSERT_FALSE(a.is_null());
  EXPECT_DOUBLE_EQ(a["sync"]["pose"]["x"].get<double>(), 3.5);
  EXPECT_TRUE(bridge_->running());
}

TEST_F(Vda5050BridgeTest, SyncsGoByUdpWhenAsked) {
  // a server with a UDP intake, and a second bridge that sends there
  const int http_port = test::free_port();
  const int udp_port = test::free_port(SOCK_DGRAM);
  auto server = test::start_udp_serve("vda_serve_udp", http_port, udp_port);
  ASSERT_TRUE(server->running()) << server->err();
  ASSERT_NO_FATAL_FAILURE(start_bridge(
      "vda_bridge_udp", {"--udp", "127.0.0.1:" + std::to_string(udp_port), "--sync-token", "tok"}));
  const double stamp = std::floor(test::unix_now()) - 1.0;
  publish("acme", "agv-9", agv_state("acme", "agv-9", stamp, 2, 3, 0, 0.2, 0, 8, 2).dump());
  ASSERT_TRUE(
      test::wait_for([&] { return !test::robot_entry(http_port, "acme-agv-9").is_null(); }, 10.0))
      << bridge_->err();
  EXPECT_DOUBLE_EQ(test::robot_entry(http_port, "acme-agv-9")["sync"]["pose"]["y"].get<double>(),
                   3.0);
}

TEST_F(Vda5050BridgeTest, AnEmptySyncTokenIsNone) {
  // --sync-token "$PSS_SYNC_TOKEN" with the variable unset, to a server that wants no token
  const int http_port = test::free_port();
  auto server =
      test::start_serve("vda_serve_open", http_port, {"--world", test::office_manifest().string()});
  ASSERT_TRUE(server->running()) << server->err();
  ASSERT_NO_FATAL_FAILURE(start_bridge(
      "vda_bridge_no_token",
      {"--server", "http://127.0.0.1:" + std::to_string(http_port), "--sync-token", ""}));
  const double stamp = std::floor(test::unix_now()) - 1.0;
  publish("acme", "agv-5", agv_state("acme", "agv-5", stamp, 2, 3, 0, 0.2, 0, 8, 2).dump());
  ASSERT_TRUE(settled(1)) << bridge_->err();
  EXPECT_FALSE(test::robot_entry(http_port, "acme-agv-5").is_null()) << bridge_->err();
  EXPECT_EQ(status()["sender"].value("rejected", -1), 0);
}

TEST_F(Vda5050BridgeTest, TheSampleStateSentByItsScriptIsARobotThatHasJustSent) {
  // samples/vda5050/publish_state.sh stamps the sample now (the file's own stamp, from 2024, made
  // a robot silent for 83 million seconds, its state clamped)
  const std::string command = std::string(PSS_SAMPLES_DIR) +
                              "/vda5050/publish_state.sh -h 127.0.0.1 -p " +
                              std::to_string(broker_port_);
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  ASSERT_TRUE(settled(1)) << bridge_->err();
  const auto state = test::get_json(server_port_, "/api/v1/robots/Acme_Robotics-AGV-0042/state");
  ASSERT_TRUE(state) << bridge_->err();
  // from the script's clock to the server's answer: well under a second, 30 s on the most
  // loaded machine (the file's own stamp would be years)
  EXPECT_LT((*state)["since_sync"].get<double>(), 30.0) << *state;
  EXPECT_GE((*state)["since_sync"].get<double>(), 0.0) << *state;
  EXPECT_FALSE(state->contains("clamped")) << *state;
}

TEST(Vda5050BridgeCli, BadCommandLinesSayWhatIsWrong) {
  for (const std::string& args :
       {std::string("bridge vda5050 --server http://127.0.0.1:1"),
        std::string("bridge vda5050 --mqtt mqtt://127.0.0.1:1"),
        std::string("bridge vda5050 --mqtt tcp://x --server http://127.0.0.1:1"),
        std::string("bridge vda5050 --mqtt mqtt://x:0 --server http://127.0.0.1:1"),
        std::string("bridge vda5050 --mqtt mqtt://x --server ftp://y"),
        std::string("bridge vda5050 --mqtt mqtt://x --server http://y --topic 'a/#/b'"),
        std::string("bridge vda5050 --mqtt mqtt://x --server http://y --bogus"),
        std::string("bridge nosuch")}) {
    const test::Run r = test::run_pss(args);
    EXPECT_EQ(r.code, 1) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
}

}  // namespace
}  // namespace pss
