// The pss command line as a user meets it: help, scan, and one-line errors for bad input.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server/run_process.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using test::office_world;
using test::run_pss;

TEST(Cli, HelpListsEverySubcommandAtTheStartOfALine) {
  const auto r = run_pss("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("\nscan "), std::string::npos) << r.out;
  EXPECT_EQ(run_pss("scan --help").code, 0);
}

TEST(Cli, UnknownCommandAndOptionsAreOneLineErrors) {
  auto r = run_pss("frobnicate");
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(test::line_count(r.err), 1) << r.err;
  r = run_pss("scan --world " + office_world() + " --pose 1,1,0 --bogus 3");
  EXPECT_NE(r.code, 0);
  EXPECT_EQ(r.err, "pss scan: unknown option --bogus (see --help)\n");
}

TEST(CliScan, PrintsLasersAndSonarsAsJson) {
  const auto world = World::load(test::office_manifest());
  const Pose2 s = *world->start();
  const std::string pose =
      std::to_string(s.x) + "," + std::to_string(s.y) + "," + std::to_string(s.theta);
  const auto r = run_pss("scan --world " + office_world() + " --pose " + pose + " --seed 7");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["lasers"].size(), 2u);
  EXPECT_EQ(j["lasers"][0]["name"], "front");
  EXPECT_EQ(j["lasers"][0]["angles"].size(), 361u);
  EXPECT_EQ(j["lasers"][0]["ranges"].size(), 361u);
  EXPECT_DOUBLE_EQ(j["lasers"][1]["pose"]["x"].get<double>(), -0.2);
  ASSERT_EQ(j["sonars"].size(), 24u);
  for (const auto& sonar : j["sonars"]) {
    EXPECT_TRUE(sonar["range"].is_null() ||
                (sonar["range"].get<double>() >= 0.0 && sonar["range"].get<double>() <= 8.0));
    EXPECT_TRUE(sonar["pose"].contains("theta"));
  }
  // deterministic for a seed, different for another
  EXPECT_EQ(run_pss("scan --world " + office_world() + " --pose " + pose + " --seed 7").out, r.out);
  EXPECT_NE(run_pss("scan --world " + office_world() + " --pose " + pose + " --seed 8").out, r.out);
}

TEST(CliScan, NoiseOffIsIdeal) {
  const auto world = World::load(test::office_manifest());
  const Pose2 s = *world->start();
  const std::string pose =
      std::to_string(s.x) + "," + std::to_string(s.y) + "," + std::to_string(s.theta);
  const auto a =
      run_pss("scan --world " + office_world() + " --pose " + pose + " --noise off --seed 1");
  const auto b =
      run_pss("scan --world " + office_world() + " --pose " + pose + " --noise off --seed 2");
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_EQ(a.out, b.out);  // the seed does not matter without noise
}

TEST(CliScan, BadInputIsOneLineAndNonZero) {
  const std::string w = " --world " + office_world();
  const std::string willow = test::willow_yaml().string();
  struct Case {
    std::string args;
    std::string expected;  // the stderr line, or a part of it
  };
  std::vector<Case> cases = {
      {"scan" + w, "missing --pose"},
      {"scan --pose 1,1,0", "missing --world"},
      {"scan" + w + " --pose 1,1", "--pose (X,Y,THETA): expected 3 comma-separated numbers"},
      {"scan" + w + " --pose nan,1,0", "is not finite"},
      {"scan" + w + " --pose 1,x,0", "is not a number"},
      {"scan" + w + " --pose -500,0,0", "--pose: pose lies outside the world"},
      {"scan" + w + " --pose 1,1,0 --noise maybe", "--noise: expected on or off"},
      {"scan" + w + " --pose 1,1,0 --seed -3", "--seed: -3 is out of range"},
      {"scan --world /nonexistent/w.json --pose 1,1,0", "/nonexistent/w.json: no such file"},
  };
  for (const auto& c : cases) {
    const auto r = run_pss(c.args);
    EXPECT_EQ(r.code, 1) << c.args;
    EXPECT_EQ(test::line_count(r.err), 1) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args;
  }
}

TEST(CliScan, PoseInsideAWallIsAnError) {
  const auto world = World::load(test::office_manifest());
  const auto& g = world->grid();
  // the first occupied cell of the grid
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      if (!g.occupied({x, y})) continue;
      const auto c = g.center_of({x, y});
      const auto r = run_pss("scan --world " + office_world() + " --pose " + std::to_string(c.x()) +
                             "," + std::to_string(c.y()) + ",0");
      EXPECT_EQ(r.code, 1);
      EXPECT_NE(r.err.find("inside an obstacle"), std::string::npos) << r.err;
      return;
    }
  }
  FAIL() << "the office has no walls";
}

}  // namespace
}  // namespace pss
