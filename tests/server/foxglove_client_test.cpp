// The official Foxglove client against the server: @foxglove/ws-protocol's FoxgloveClient (node,
// tests/foxglove/client_test.mjs; scripts/setup.sh installs it, pinned by
// tests/foxglove/package-lock.json, into the build tree) connects to the Foxglove server and the
// HTTP API in-process, with the robot "demo" driving in the office. It reads the channels,
// subscribes to all, decodes the messages, checks poses against /state at their stamps, watches
// a client that stops reading be dropped while it keeps its rate, sees the 33rd of 32 clients
// refused and a malformed frame close that client only, and checks that the layout
// samples/foxglove/pss.json names only what the server advertises.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "pss/predictor/planner.hpp"
#include "pss/server/foxglove_server.hpp"
#include "pss/server/http_server.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/service.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

std::string run(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return "";
  std::string output;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) output += buf;
  pclose(pipe);
  return output;
}

TEST(FoxgloveClient, TheOfficialClientReadsDecodesAndMatchesTheState) {
  ASSERT_EQ(std::system("node --version > /dev/null 2>&1"), 0)
      << "node is not installed: run scripts/setup.sh";
  const std::filesystem::path client = PSS_FOXGLOVE_CLIENT_DIR;
  ASSERT_TRUE(std::filesystem::exists(client / "node_modules/@foxglove/ws-protocol/package.json"))
      << "the Foxglove client is not installed in " << client
      << ": run scripts/setup.sh (with PSS_BUILD_DIR set to this build tree)";

  Metrics metrics;
  const ValueIterationPlanner planner(test::office());
  Service service(test::office(), planner, {}, metrics);
  HttpServer http(service, metrics, nullptr);
  const int http_port = http.bind("127.0.0.1", 0);
  http.start();
  FoxgloveOptions options;
  options.stall_timeout = 1.0;
  // the map (276 KB for the office) cannot all wait in the kernel for a client that stops reading
  options.socket_send_buffer = 8 * 1024;
  FoxgloveServer foxglove(service, metrics, options);
  const int port = foxglove.bind("127.0.0.1", 0);
  foxglove.start();

  // the demo robot driving along the corridor towards its goal, as the layout expects it
  const double stamp = service.now() - 0.5;
  std::ostringstream sync;
  sync.precision(17);
  sync << R"({"stamp": )" << stamp << R"(, "pose": {"x": 3.0, "y": 2.0, "theta": 0.0},)"
       << R"( "velocity": {"v": 0.3, "omega": 0.0}, "goal": {"x": 8.0, "y": 4.0}})";
  ASSERT_TRUE(service.submit_sync("demo", sync.str(), std::nullopt, "http").accepted);

  const std::string output = run("node " PSS_FOXGLOVE_TEST_DIR "/client_test.mjs " +
                                 client.string() + " ws://127.0.0.1:" + std::to_string(port) +
                                 " http://127.0.0.1:" + std::to_string(http_port) +
                                 " " PSS_SAMPLES_DIR "/foxglove/pss.json");
  foxglove.stop();
  http.stop();
  const auto r = nlohmann::json::parse(output, nullptr, false);
  ASSERT_TRUE(r.is_object()) << output;
  ASSERT_FALSE(r.contains("failure")) << r["failure"].get<std::string>();
  ASSERT_EQ(r["ok"], true) << output;
  EXPECT_TRUE(r["errors"].empty()) << r["errors"].dump();

  // 1. the server and its channels, each schema JSON titled by its name
  EXPECT_EQ(r["info"]["capabilities"], nlohmann::json({"time"}));
  EXPECT_EQ(r["info"]["supportedEncodings"], nlohmann::json({"json"}));
  std::map<std::string, std::string> schemas;
  for (const auto& c : r["channels"]) {
    EXPECT_EQ(c["encoding"], "json");
    EXPECT_EQ(c["schemaEncoding"], "jsonschema");
    EXPECT_EQ(c["title"], c["schemaName"]);
    schemas[c["topic"]] = c["schemaName"];
  }
  EXPECT_EQ(schemas,
            (std::map<std::string, std::string>{{"/map", "foxglove.Grid"},
                                                {"/tf", "foxglove.FrameTransforms"},
                                                {"/pss/demo/pose", "foxglove.PoseInFrame"},
                                                {"/pss/demo/scene", "foxglove.SceneUpdate"},
                                                {"/pss/demo/sync", "pss.SyncMessage"}}));

  // 2. decoded: the map once (the office's grid, cell for cell in size), the others at 10 Hz
  //    over 3 s (30 ticks; a loaded 2-core machine may skip some, not most), the sync once
  const auto& counts = r["counts"];
  EXPECT_EQ(counts["/map"], 1);
  for (const char* topic : {"/tf", "/pss/demo/pose", "/pss/demo/scene"}) {
    EXPECT_GE(counts[topic].get<int>(), 21) << topic;
    EXPECT_LE(counts[topic].get<int>(), 31) << topic;
  }
  EXPECT_EQ(r["sync"], nlohmann::json({stamp}));
  const OccupancyGrid& grid = test::office().grid();
  EXPECT_EQ(r["map"]["columns"], grid.width());
  EXPECT_EQ(r["map"]["rows"], grid.height());
  EXPECT_EQ(r["map"]["occupied"], grid.occupied_count());
  EXPECT_EQ(r["map"]["frame"], "map");
  EXPECT_EQ(r["frames"], nlohmann::json({"demo/base_link", "demo/extrapolated"}));
  EXPECT_EQ(r["entities"],
            nlohmann::json({"demo/goal", "demo/predicted_path", "demo/robot", "demo/spread"}));

  // 3. poses as /state has them at their stamps: the same predictor at the same time (equal; the
  //    issue's bound is 1 mm), and each header's nanoseconds the message's own stamp
  EXPECT_EQ(r["pose"]["checked"], 5);
  EXPECT_LE(r["pose"]["worst_m"].get<double>(), 1e-3);
  EXPECT_EQ(r["pose"]["headers"], true);

  // 4. the client that stopped reading went after its write stalled 1 s; meanwhile this one kept
  //    10 Hz (at least 8: the same allowance for skipped ticks as above)
  ASSERT_TRUE(r["slow"]["dropped_after_s"].is_number()) << r["slow"].dump();
  EXPECT_LT(r["slow"]["dropped_after_s"].get<double>(), 10.0) << r["slow"].dump();
  EXPECT_GE(r["slow"]["fast_rate"].get<double>(), 8.0) << r["slow"].dump();
  EXPECT_EQ(r["slow"]["clients"], 1);

  // 5. 32 connected, the 33rd closed with 1013 (try again later) and why, after its handshake
  EXPECT_EQ(r["limit"]["connected"], 32);
  EXPECT_EQ(r["limit"]["code"], 1013);
  EXPECT_EQ(r["limit"]["reason"],
            "too many Foxglove clients: 32 are connected (--max-foxglove-clients 32); retry later");

  // 6. a malformed frame: that client closed with 1007 and the reason, the others served on
  EXPECT_EQ(r["malformed"]["code"], 1007);
  EXPECT_EQ(r["malformed"]["reason"], "malformed message: not JSON");
  EXPECT_GE(r["malformed"]["others_go_on"].get<int>(), 5);  // 1 s at 10 Hz, as above

  // 7. the layout names the map, the scene, the pose and the sync of the demo robot, follows its
  //    frame, and nothing the server does not advertise
  EXPECT_EQ(r["layout"]["topics"],
            nlohmann::json({"/map", "/pss/demo/pose", "/pss/demo/scene", "/pss/demo/sync"}));
  EXPECT_EQ(r["layout"]["follows"], nlohmann::json({"demo/base_link"}));
  EXPECT_TRUE(r["layout"]["unknown"].empty()) << r["layout"].dump();
  EXPECT_TRUE(r["layout"]["unknown_frames"].empty()) << r["layout"].dump();
}

}  // namespace
}  // namespace pss
