// The browser viewer in a real headless browser: Debian's chromium driven over the DevTools
// protocol by tests/browser/viewer_test.mjs (node). The default view shows the robot (its
// pixels differ from a render without it) and the spread of its state reply, and fits a 1280 x
// 800 window; the MJPEG stream updates after a new sync, the fleet list follows a new robot, side
// by side is side by side at 1280 wide, a phone's width scrolls only vertically, and the console
// shows no errors; the plan's legend names its marks and the extrapolation ghost over the robot
// leaves both visible.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "gtest/gtest.h"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"
#include "pss/renderer/camera.hpp"
#include "pss/renderer/gl_context.hpp"
#include "pss/renderer/image.hpp"
#include "pss/renderer/renderer.hpp"
#include "pss/server/http_server.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/render_pool.hpp"
#include "pss/server/service.hpp"
#include "pss/server/stream_hub.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

std::string find_chromium() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (std::filesystem::exists(p)) return p;
  return {};
}

std::string standing_sync(double stamp, double x, std::uint64_t seq) {
  std::ostringstream s;
  s.precision(17);
  s << R"({"stamp": )" << stamp << R"(, "seq": )" << seq << R"(, "pose": {"x": )" << x
    << R"(, "y": 0.0, "theta": 0.0}, "velocity": {"v": 0.0, "omega": 0.0}})";
  return s.str();
}

// pixels whose colours differ by more than `threshold` (sum over r, g, b)
double differing_fraction(const Image& a, const Image& b, int threshold) {
  std::size_t n = 0;
  for (std::size_t i = 0; i + 2 < a.pixels.size(); i += 3) {
    const int d = std::abs(a.pixels[i] - b.pixels[i]) +
                  std::abs(a.pixels[i + 1] - b.pixels[i + 1]) +
                  std::abs(a.pixels[i + 2] - b.pixels[i + 2]);
    if (d > threshold) ++n;
  }
  return static_cast<double>(n) / static_cast<double>(a.pixels.size() / 3);
}

TEST(ServerBrowser, ViewerShowsTheRobotStreamsAndFollowsTheFleet) {
  const std::string chromium = find_chromium();
  ASSERT_FALSE(chromium.empty())
      << "chromium is not installed: run scripts/setup.sh (it installs chromium for this test)";
  ASSERT_EQ(std::system("node --version > /dev/null 2>&1"), 0)
      << "node is not installed: run scripts/setup.sh";

  const auto world = World::load(test::office_manifest());
  const ValueIterationPlanner planner(*world);
  Metrics metrics;
  Service service(*world, planner, {}, metrics);
  RenderPoolOptions render;
  render.backend = gl_backend_from_env(GlBackend::osmesa);
  RenderPool pool(*world, render, metrics);
  HttpServer http(service, metrics, &pool);
  const int port = http.bind("127.0.0.1", 0);
  http.start();

  // a robot standing still in the corridor: PSS keeps it where its sync put it
  const double now = service.now();
  ASSERT_TRUE(
      service.submit_sync("viewer", standing_sync(now, 3.0, 1), std::nullopt, "http").accepted);

  const auto dir = test::output_dir() / "server_browser";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "profile");
  const std::string base = "http://127.0.0.1:" + std::to_string(port);
  const std::string command = "node " PSS_BROWSER_DIR "/viewer_test.mjs " + chromium + " " +
                              (dir / "profile").string() + " " + base + " " + dir.string() + " '" +
                              standing_sync(now + 1.0, 9.0, 2) + "' '" +
                              standing_sync(now + 1.0, 12.0, 1) + "'";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) output += buf;
  const int rc = pclose(pipe);
  const StreamCounters streams = http.streams().counters();
  http.stop();
  const auto result = nlohmann::json::parse(output, nullptr, false);
  ASSERT_TRUE(result.is_object()) << output;
  EXPECT_EQ(rc, 0) << output;
  EXPECT_EQ(result["ok"], true) << output;
  EXPECT_TRUE(result["errors"].empty()) << result["errors"].dump();
  ASSERT_FALSE(result.contains("failure")) << result["failure"];
  EXPECT_EQ(result["title"], "PSS viewer");

  // 1. the default view follows the robot, and the robot is on the plan: most pixels of its
  //    marker (an 11 x 11 square round its pose) differ from the plan without robots
  EXPECT_EQ(result["camera"], "follow");
  EXPECT_GT(result["plan"]["differ"].get<int>(), result["plan"]["total"].get<int>() / 2)
      << result["plan"].dump();
  // the spread of the real state?spread=1 reply the page got (PSS's, growing with the time since
  // the sync: the page waited for a disc wider than the robot's marker): the caption shows it as
  // "±S m", and its disc is drawn just inside S from the robot at every one of 16 points round it
  // and at none of 16 points 2 px beyond S (that radius, not a larger one)
  const auto& reply = result["reply_spread"];
  ASSERT_TRUE(reply.is_object()) << output;
  EXPECT_GT(reply["spread"].get<double>(), 0.0) << reply.dump();
  EXPECT_NE(reply["caption"].get<std::string>().find(reply["text"].get<std::string>()),
            std::string::npos)
      << reply.dump();
  EXPECT_GT(reply["radius_px"].get<double>(), reply["marker_px"].get<double>()) << reply.dump();
  EXPECT_EQ(reply["differ"], reply["total"]) << reply.dump();
  EXPECT_EQ(reply["differ_outside"], 0) << reply.dump();
  // a larger spread, a larger disc: every pixel 1 m from the robot changes under a 1.5 m spread
  // (a translucent blue over the plan); without one nothing is drawn there
  EXPECT_EQ(result["spread"]["differ"], result["spread"]["total"]) << result["spread"].dump();
  // the ghost over the standing robot: both visible where they overlap (the ghost's dashes and
  // the robot's stroke on the marker's edge), the robot's fill untouched by the ghost, and the
  // plan's legend naming each mark
  const auto& ghost = result["ghost"];
  EXPECT_LT(ghost["apart_m"].get<double>(), 0.01) << ghost.dump();  // standing: one place
  EXPECT_GT(ghost["blue"].get<int>(), 0) << ghost.dump();
  EXPECT_GT(ghost["white"].get<int>(), 0) << ghost.dump();
  EXPECT_EQ(ghost["blue_off"], 0) << ghost.dump();
  EXPECT_EQ(ghost["inside_same"], ghost["inside_total"]) << ghost.dump();
  EXPECT_EQ(ghost["legend"],
            "✕goal robot (PSS) extrapolation ghost spread (1σ) newest sync robot's plan");
  EXPECT_EQ(ghost["legend_shown"], true);
  // and in the 3D view: the frame shown is the follow camera's render with the robot (JPEG and
  // the browser's decoder: a few levels per pixel, edges ringing), and differs from the same
  // view rendered without it where the robot stands (the B21 covers about 4% of this view)
  const Image shown = read_png(dir / "default_frame.png");
  ASSERT_EQ(shown.width, 640);
  ASSERT_EQ(shown.height, 480);
  const Pose2 pose{3.0, 0.0, 0.0};
  const Camera camera = make_camera(*world, "follow", pose, 640.0 / 480.0);
  Renderer renderer(gl_backend_from_env(GlBackend::osmesa));
  Scene with;
  with.robots.push_back({pose, {1, 1, 1, 0}, false, "pss"});
  with.robots.push_back(ghost_robot(pose, 1, "extrapolation"));
  const Image expected = renderer.render(*world, with, camera, 640, 480);
  const Image empty = renderer.render(*world, Scene{}, camera, 640, 480);
  // JPEG at quality 80: under 1% of the pixels off by more than 60 of 765 (block edges)
  EXPECT_LT(differing_fraction(shown, expected, 60), 0.01);
  EXPECT_GT(differing_fraction(shown, empty, 60), 0.02);
  EXPECT_GT(differing_fraction(expected, empty, 60), 0.02);

  // the default view fits the 1280 x 800 window unscrolled: the 3D frame and its caption inside
  // it, and the plan (beside the view, the office being a long building)
  const auto& fit = result["fit"];
  EXPECT_EQ(fit["wide_world"], true) << "the office is a long building: " << fit.dump();
  const double width = fit["width"].get<double>(), height = fit["height"].get<double>();
  EXPECT_EQ(width, 1280.0) << fit.dump();
  EXPECT_EQ(height, 800.0) << fit.dump();
  EXPECT_EQ(fit["scroll_y"].get<double>(), 0.0) << fit.dump();
  for (const char* box : {"frame", "caption", "plan"}) {
    EXPECT_GE(fit[box]["top"].get<double>(), 0.0) << box << ": " << fit.dump();
    EXPECT_LE(fit[box]["bottom"].get<double>(), height) << box << ": " << fit.dump();
    EXPECT_LE(fit[box]["right"].get<double>(), width) << box << ": " << fit.dump();
  }
  // the caption under the frame, and a 3D view still large (most of half the width)
  EXPECT_GE(fit["caption"]["top"].get<double>(), fit["frame"]["bottom"].get<double>());
  EXPECT_GT(fit["frame"]["width"].get<double>(), 560.0) << fit.dump();

  // 2. the frames came by the stream and it updated after the new sync
  EXPECT_EQ(result["posted"], 200);
  EXPECT_EQ(result["second"]["mode"], "stream") << result["second"].dump();
  EXPECT_NE(result["second"]["src"].get<std::string>().find("/stream.mjpeg?"), std::string::npos);
  EXPECT_NE(result["second"]["hash"], result["first"]["hash"]);
  EXPECT_GT(streams.delivered, 10u);

  // 3. the fleet list and the robot menu follow a new robot
  EXPECT_EQ(result["posted_new"], 200);
  EXPECT_EQ(result["fleet"], nlohmann::json({"newcomer", "viewer"}));
  EXPECT_EQ(result["options"], nlohmann::json({"newcomer", "viewer"}));

  // 4. side by side at 1280 wide: on one row, next to each other, each nearly half the width
  const auto& side = result["side"];
  EXPECT_NEAR(side["left"][1].get<double>(), side["right"][1].get<double>(), 1.0) << side.dump();
  EXPECT_GT(side["right"][0].get<double>(),
            side["left"][0].get<double>() + side["left"][2].get<double>());
  EXPECT_GT(side["left"][2].get<double>(), 560.0);
  EXPECT_GT(side["right"][2].get<double>(), 560.0);
  EXPECT_LE(side["scroll_width"].get<double>(), 1280.0);

  // 5. a phone's width: nothing wider than the screen
  const auto& phone = result["phone"];
  EXPECT_LE(phone["scroll_width"].get<double>(), 390.0) << phone.dump();
  EXPECT_LE(phone["frame_width"].get<double>(), 390.0);
  EXPECT_LE(phone["plan_width"].get<double>(), 390.0);
}

}  // namespace
}  // namespace pss
