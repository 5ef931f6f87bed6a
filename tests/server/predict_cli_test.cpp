// pss predict as a user runs it: the JSONL format, exact time echo at Unix-time stamps, query
// times before the first sync, time ranges, robot selection and the error paths.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pss/predictor/motion_model.hpp"
#include "server/run_process.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using nlohmann::json;
using test::lines_of;
using test::office_world;
using test::run_pss;
using test::write_file;

std::string sync_line(double stamp, double x, double v, double omega,
                      const std::string& robot = "rhino") {
  json j = {{"robot", robot},
            {"stamp", stamp},
            {"pose", {{"x", x}, {"y", 0.0}, {"theta", 0.0}}},
            {"velocity", {{"v", v}, {"omega", omega}}},
            {"goal", {{"x", 20.0}, {"y", 0.0}}}};
  return j.dump() + "\n";
}

TEST(PredictCli, PrintsOneLinePerQueryInTheDesignFormat) {
  const std::string syncs = write_file(
      "predict_basic.jsonl", sync_line(10.0, 2.5, 0.4, 0.0) + sync_line(16.0, 4.9, 0.4, 0.0));
  for (const char* kind_name : {"pss", "extrapolation", "pursuit"}) {
    const std::string kind = kind_name;
    const auto r = run_pss("predict --world " + office_world() + " --syncs " + syncs +
                           " --times 10:20:0.5 --predictor " + kind);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto lines = lines_of(r.out);
    ASSERT_EQ(lines.size(), 21u) << kind;  // 10, 10.5, .. 20: END included
    const std::vector<std::string> keys = {"t", "x",     "y",          "theta",
                                           "v", "omega", "since_sync", "predictor"};
    std::string first_line = r.out.substr(0, r.out.find('\n'));
    std::size_t at = 0;
    for (const auto& k : keys) {  // in this order
      const auto pos = first_line.find("\"" + k + "\":", at);
      ASSERT_NE(pos, std::string::npos) << k << " in " << first_line;
      at = pos;
    }
    for (const auto& l : lines) {
      EXPECT_EQ(l.size(), keys.size());
      EXPECT_EQ(l["predictor"], kind);
    }
    EXPECT_EQ(lines[0]["since_sync"], 0.0);
    EXPECT_EQ(lines[12]["t"], 16.0);
    EXPECT_EQ(lines[12]["since_sync"], 0.0);  // the second sync takes over at its stamp
    EXPECT_EQ(lines[12]["x"], 4.9);
  }
}

TEST(PredictCli, ExtrapolationIsTheConstantArc) {
  const std::string syncs = write_file("predict_arc.jsonl", sync_line(0.0, 2.5, 0.4, 0.1));
  const auto r = run_pss("predict --world " + office_world() + " --syncs " + syncs +
                         " --times 3:3:1 --predictor extrapolation");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 1u);
  const Pose2 p = arc_step({2.5, 0.0, 0.0}, 0.4, 0.1, 3.0);
  EXPECT_EQ(lines[0]["x"].get<double>(), p.x);  // printed round-trippably
  EXPECT_EQ(lines[0]["theta"].get<double>(), p.theta);
}

TEST(PredictCli, EchoesUnixTimesExactlyAndSkipsTimesBeforeTheFirstSync) {
  const std::string syncs =
      write_file("predict_unix.jsonl", sync_line(1700000000.125, 2.5, 0.3, 0.0));
  // unsorted on purpose: printed in the order given; the first is before the sync
  const std::string times = write_file(
      "predict_unix_times.txt", "1700000000.1\n# a comment\n\n1700000003.123457\n1700000000.9\n");
  const auto r =
      run_pss("predict --world " + office_world() + " --syncs " + syncs + " --times " + times);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 2u) << r.out;
  EXPECT_NE(r.out.find("{\"t\":1700000003.123457,"), std::string::npos) << r.out;
  EXPECT_EQ(lines[0]["t"].get<double>(), 1700000003.123457);
  EXPECT_EQ(lines[1]["t"].get<double>(), 1700000000.9);
  EXPECT_EQ(lines[0]["since_sync"].get<double>(), 1700000003.123457 - 1700000000.125);
}

TEST(PredictCli, RangeKeepsItsFractionsAtUnixTimes) {
  const std::string syncs =
      write_file("predict_range.jsonl", sync_line(1700000000.0, 2.5, 0.3, 0.0));
  const auto r = run_pss("predict --world " + office_world() + " --syncs " + syncs +
                         " --times 1700000000.1:1700000001.1:0.1 --predictor extrapolation");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 11u);  // computed as START + i * STEP, END included
  EXPECT_EQ(lines[0]["t"].get<double>(), 1700000000.1);
  EXPECT_EQ(lines[10]["t"].get<double>(), 1700000001.1);
  EXPECT_EQ(lines[3]["t"].get<double>(), 1700000000.1 + 3 * 0.1);
}

TEST(PredictCli, AMalformedLineStopsWithItsNumberUnlessSkipped) {
  const std::string syncs = write_file("predict_bad.jsonl", sync_line(0.0, 2.5, 0.3, 0.0) +
                                                                "\n{\"stamp\": 6, \"pose\": 3}\n" +
                                                                sync_line(12.0, 5.0, 0.3, 0.0));
  auto r = run_pss("predict --world " + office_world() + " --syncs " + syncs + " --times 0:20:1");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err, "pss predict: " + syncs + ":3: pose: expected an object, got 3\n");
  EXPECT_TRUE(r.out.empty());
  r = run_pss("predict --world " + office_world() + " --syncs " + syncs +
              " --times 0:20:1 --skip-invalid");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(lines_of(r.out).size(), 21u);
  EXPECT_EQ(r.err, "pss predict: skipped 1 invalid lines of " + syncs + "\n");
}

TEST(PredictCli, ChoosesTheRobot) {
  const std::string syncs = write_file(
      "predict_two.jsonl", sync_line(0.0, 2.5, 0.3, 0.0, "a") + sync_line(1.0, 8.0, 0.3, 0.0, "b"));
  auto r = run_pss("predict --world " + office_world() + " --syncs " + syncs + " --times 0:2:1");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err, "pss predict: " + syncs +
                       " holds syncs of several robots (a, b): choose one with --robot\n");
  r = run_pss("predict --world " + office_world() + " --syncs " + syncs +
              " --times 0:2:1 --robot b");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 2u);  // b's first sync is at 1
  EXPECT_EQ(lines[0]["x"], 8.0);
  r = run_pss("predict --world " + office_world() + " --syncs " + syncs +
              " --times 0:2:1 --robot c");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(test::line_count(r.err), 1) << r.err;
}

TEST(PredictCli, BadArgumentsAreOneLineErrors) {
  const std::string syncs = write_file("predict_ok.jsonl", sync_line(0.0, 2.5, 0.3, 0.0));
  const std::string base = "predict --world " + office_world() + " --syncs " + syncs;
  for (const std::string& args :
       {base + " --times 0:1:1 --predictor kalman", base + " --times 5:1:1",
        base + " --times 0:1:0", base + " --times 0:1", base + " --times nonexistent.txt",
        "predict --world " + office_world() + " --syncs /nonexistent.jsonl --times 0:1:1", base}) {
    const auto r = run_pss(args);
    EXPECT_EQ(r.code, 1) << args;
    EXPECT_EQ(test::line_count(r.err), 1) << args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << args;
  }
  EXPECT_EQ(run_pss("predict --help").code, 0);
  const std::string times = write_file("predict_bad_times.txt", "1\nsoon\n");
  const auto r = run_pss(base + " --times " + times);
  EXPECT_EQ(r.err, "pss predict: " + times + ":2: 'soon' is not a number\n");
}

}  // namespace
}  // namespace pss
