// pss simulate and pss experiment as a user runs them, and the per-run files re-scored
// independently of results.json.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "server/run_process.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

namespace fs = std::filesystem;
using test::office_world;
using test::read_jsonl;
using test::run_pss;

const char* kTour = R"({"start":{"x":2.5,"y":0,"theta":0},"goals":[{"x":11.25,"y":3.72,"dwell":2},
                        {"x":15.75,"y":-3.72,"dwell":2}]})";

TEST(CliSimulate, WritesTruthAndSyncs) {
  const auto mission = fs::path(test::write_file("sim_tour.json", kTour));
  const fs::path out = test::output_dir() / "sim_out";
  fs::remove_all(out);
  const auto r = run_pss("simulate --world " + office_world() + " --mission " + mission.string() +
                         " --seed 2 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["goals_reached"], 2);
  const auto truth = read_jsonl(out / "truth.jsonl");
  const auto syncs = read_jsonl(out / "syncs.jsonl");
  ASSERT_GT(truth.size(), 100u);
  for (const char* key : {"t", "x", "y", "theta", "v", "omega"})
    EXPECT_TRUE(truth[0].contains(key)) << key;
  // the syncs are in the format pss predict reads: it replays them
  const auto p = run_pss("predict --world " + office_world() + " --syncs " +
                         (out / "syncs.jsonl").string() + " --times 1:3:1 --predictor pss");
  EXPECT_EQ(p.code, 0) << p.err;
  EXPECT_EQ(test::line_count(p.out), 3);
}

TEST(CliExperiment, WritesResultsThatTheRunFilesReproduce) {
  const auto mission = fs::path(test::write_file("exp_tour.json", kTour));
  const fs::path out = test::output_dir() / "exp_out";
  fs::remove_all(out);
  const auto r = run_pss("experiment --world " + office_world() + " --mission " + mission.string() +
                         " --runs 2 --people 1 --no-plots --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(out / "results.json");
  const auto results = nlohmann::json::parse(in);
  EXPECT_EQ(results["runs"], 2);
  for (const char* key : {"length_m", "duration_s", "mean_speed"})
    EXPECT_GT(results["mission"][key].get<double>(), 0.0);
  EXPECT_TRUE(fs::exists(out / "results.md"));

  // re-score: join each predictor's lines with the truth by time, bin by time since the sync
  for (const std::string name : {"pss", "extrapolation"}) {
    const auto& p = results["predictors"][name];
    ASSERT_EQ(p["by_gap"].size(), 20u);
    ASSERT_EQ(p["by_distance"].size(), 16u);
    std::vector<double> sum(20, 0.0);
    std::vector<std::size_t> n(20, 0);
    for (int k = 0; k < 2; ++k) {
      const fs::path dir = out / "runs" / std::to_string(k);
      std::map<double, nlohmann::json> truth;
      for (const auto& t : read_jsonl(dir / "truth.jsonl")) truth[t["t"].get<double>()] = t;
      ASSERT_FALSE(read_jsonl(dir / "syncs.jsonl").empty());
      for (const auto& line : read_jsonl(dir / (name + ".jsonl"))) {
        const auto it = truth.find(line["t"].get<double>());
        ASSERT_NE(it, truth.end()) << "a prediction at a time the truth does not have";
        const double e = std::hypot(line["x"].get<double>() - it->second["x"].get<double>(),
                                    line["y"].get<double>() - it->second["y"].get<double>());
        const int bin = static_cast<int>(std::floor(line["since_sync"].get<double>()));
        if (bin < 0 || bin >= 20) continue;
        sum[bin] += e;
        ++n[bin];
      }
    }
    for (int b = 0; b < 20; ++b) {
      EXPECT_EQ(p["by_gap"][b]["samples"].get<std::size_t>(), n[b]) << name << " bin " << b;
      // the same sums in another order: rounding only
      if (n[b] > 0) {
        EXPECT_NEAR(p["by_gap"][b]["mean"].get<double>(), sum[b] / n[b], 1e-9)
            << name << " bin " << b;
      }
    }
  }
}

TEST(CliExperiment, BadMissionsAreOneLineErrors) {
  const fs::path out = test::output_dir() / "exp_bad";
  struct Case {
    std::string mission;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {R"({"start":{"x":2.5,"y":0},"goals":[]})", "the goal list is empty"},
      {R"({"start":{"x":2.5,"y":0},"goals":[{"x":4.5,"y":3}]})",
       "goal 1 (4.50, 3.00) lies inside a wall"},
      {R"({"start":{"x":2.5,"y":0},"goals":[{"x":11,"y":3},{"x":300,"y":0}]})",
       "goal 2 (300.00, 0.00) lies outside the map"},
      {"{\"start\": {\"x\": 2.5, \"y\": 0},\n \"goals\": [{\"x\": 11 \"y\": 3}]}",
       ":2: malformed JSON"},
  };
  for (const auto& c : cases) {
    const auto mission = fs::path(test::write_file("bad_mission.json", c.mission));
    for (const char* command : {"experiment", "simulate"}) {
      const std::string runs = std::string(command) == "experiment" ? " --runs 1" : "";
      const auto r = run_pss(std::string(command) + " --world " + office_world() + " --mission " +
                             mission.string() + runs + " --out " + out.string());
      EXPECT_EQ(r.code, 1) << c.mission;
      EXPECT_EQ(test::line_count(r.err), 1) << r.err;
      EXPECT_NE(r.err.find(c.expected), std::string::npos) << r.err;
    }
  }
  const auto r = run_pss("experiment --world " + office_world() +
                         " --mission /nonexistent.json --out " + out.string());
  EXPECT_EQ(r.code, 1);
  const auto loss = run_pss("experiment --world " + office_world() +
                            " --mission x --loss 1 --out " + out.string());
  EXPECT_NE(loss.err.find("--loss must lie in [0, 1)"), std::string::npos) << loss.err;
}

}  // namespace
}  // namespace pss
