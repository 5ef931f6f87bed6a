// pss predict: replays a sync log and prints the predicted state at each query time, as a viewer
// would have seen it (a query at t knows only the syncs stamped <= t; paper 3.5 and 4).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/world_options.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/predictor.hpp"
#include "pss/predictor/sync_message.hpp"
#include "pss/predictor/world.hpp"

namespace pss::cli {

namespace {

constexpr std::size_t kMaxTimes = 10'000'000;

// START:END:STEP, END included: START + i * STEP for i = 0.. while it does not pass END by more
// than rounding (the last one is END itself when it lands on it)
std::vector<double> time_range(const std::string& text) {
  const auto first = text.find(':'), second = text.find(':', first + 1);
  if (second == std::string::npos || text.find(':', second + 1) != std::string::npos)
    throw Error("--times: '" + text + "' is neither a file nor START:END:STEP");
  const double start = parse_number(text.substr(0, first), "--times START");
  const double end = parse_number(text.substr(first + 1, second - first - 1), "--times END");
  const double step = parse_number(text.substr(second + 1), "--times STEP");
  if (!(step > 0.0)) throw Error("--times: STEP must be positive, got '" + text + "'");
  if (end < start) throw Error("--times: END is before START in '" + text + "'");
  // a few units in the last place of the times, in steps: 1.7e9 s has 0.24 us resolution
  const double ulp = std::nextafter(std::max(std::abs(start), std::abs(end)), INFINITY) -
                     std::max(std::abs(start), std::abs(end));
  const double slack = std::max(1e-9, 4.0 * ulp / step);
  const double count = std::floor((end - start) / step + slack) + 1.0;
  if (count > static_cast<double>(kMaxTimes))
    throw Error("--times: '" + text + "' makes more than " + std::to_string(kMaxTimes) + " times");
  std::vector<double> times(static_cast<std::size_t>(count));
  for (std::size_t i = 0; i < times.size(); ++i) times[i] = start + static_cast<double>(i) * step;
  if (std::abs(times.back() - end) <= slack * step) times.back() = end;
  return times;
}

// one time a line; blank lines and # comments are skipped
std::vector<double> time_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot open the times file");
  std::vector<double> times;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    const auto b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    const auto e = line.find_last_not_of(" \t\r");
    times.push_back(
        parse_number(line.substr(b, e - b + 1), path.string() + ":" + std::to_string(number)));
    if (times.size() > kMaxTimes)
      throw Error(path.string() + ": more than " + std::to_string(kMaxTimes) + " times");
  }
  return times;
}

std::vector<double> query_times(const std::string& text) {
  if (std::filesystem::is_regular_file(text)) return time_file(text);
  return time_range(text);
}

std::string robot_list(const std::vector<std::string>& robots) {
  std::string out;
  for (const auto& r : robots) out += (out.empty() ? "" : ", ") + (r.empty() ? "(unnamed)" : r);
  return out;
}

// the accepted syncs of the robot asked for (or of the log's only robot)
SyncLog robot_log(const std::vector<SyncMessage>& messages, const std::string& name,
                  const std::optional<std::string>& robot) {
  std::vector<std::string> robots;
  for (const auto& m : messages)
    if (std::find(robots.begin(), robots.end(), m.robot) == robots.end()) robots.push_back(m.robot);
  if (robots.empty()) throw Error(name + ": no sync messages");
  std::string chosen;
  if (robot) {
    if (std::find(robots.begin(), robots.end(), *robot) == robots.end())
      throw Error("--robot: no syncs of '" + *robot + "' in " + name +
                  " (robots: " + robot_list(robots) + ")");
    chosen = *robot;
  } else if (robots.size() > 1) {
    throw Error(name + " holds syncs of several robots (" + robot_list(robots) +
                "): choose one with --robot");
  } else {
    chosen = robots.front();
  }
  SyncLog log;
  for (const auto& m : messages)
    if (m.robot == chosen) log.add(m);
  return log;
}

}  // namespace

int run_predict(int argc, char** argv) {
  std::vector<OptionSpec> specs = {
      {"syncs", "S.jsonl", "sync log: one sync message (JSON) a line, in arrival order"},
      {"times", "T", "query times: a file with one time a line, or START:END:STEP (END included)"},
      {"predictor", "NAME", "pss (default), extrapolation or pursuit"},
      {"robot", "R", "the robot whose syncs to replay (needed when the log has several)"},
      {"skip-invalid", "",
       "skip malformed lines of the log (counted on stderr) instead of failing"},
      {"spread", "",
       "add \"spread\" to every line: the 1-sigma radius (m) of where the robot may be "
       "(pss only; an ensemble of rollouts)"},
  };
  prepend_world_options(specs);
  const Args args(specs, argc, argv);
  if (args.help()) {
    std::cout << usage(
        "predict",
        "--world W --syncs S.jsonl --times T [--predictor pss|extrapolation|pursuit] [--robot R] "
        "[--skip-invalid] [--spread]",
        "Replays a sync log and prints one JSON line per query time, in the order given:\n"
        "  {\"t\",\"x\",\"y\",\"theta\",\"v\",\"omega\",\"since_sync\",\"predictor\"}\n"
        "A query at t uses only the syncs stamped <= t, as a viewer would have them; a time\n"
        "before the first sync prints no line. Syncs not newer than the newest one before them\n"
        "are dropped (state-less sync). t is echoed with full double precision.",
        specs);
    return 0;
  }

  // check the cheap arguments before loading anything
  const std::string kind = args.string_or("predictor", "pss");
  if (kind != "pss" && kind != "extrapolation" && kind != "pursuit")
    throw Error("--predictor: expected pss, extrapolation or pursuit, got '" + kind + "'");
  const std::optional<std::string> robot =
      args.has("robot") ? std::optional<std::string>(args.string("robot")) : std::nullopt;
  const std::vector<double> times = query_times(args.string("times"));
  const std::string syncs_path = args.string("syncs");
  std::size_t skipped = 0;
  const auto messages = read_sync_log(std::filesystem::path(syncs_path),
                                      args.flag("skip-invalid") ? &skipped : nullptr);
  if (skipped > 0)
    std::cerr << "pss predict: skipped " << skipped << " invalid lines of " << syncs_path << "\n";
  const SyncLog log = robot_log(messages, syncs_path, robot);
  if (log.dropped() > 0)
    std::cerr << "pss predict: dropped " << log.dropped()
              << " syncs not newer than the one before\n";

  const auto world = load_world(args);
  const ValueIterationPlanner planner(*world);
  const auto predictor = make_predictor(kind, *world, planner);
  if (args.flag("spread")) {
    if (kind != "pss") throw Error("--spread: only pss has a spread, not " + kind);
    predictor->enable_spread(true);
  }

  // answer in time order (forward queries continue the rollout), print in the order given
  std::vector<std::size_t> order(times.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return times[a] < times[b]; });
  std::vector<std::optional<PredictedState>> answers(times.size());
  const auto& syncs = log.messages();
  std::size_t next = 0;
  for (const std::size_t q : order) {
    const double t = times[q];
    while (next < syncs.size() && syncs[next].stamp <= t) predictor->sync(syncs[next++]);
    if (predictor->synced()) answers[q] = predictor->predict(t);
  }

  std::string out;
  for (const auto& a : answers) {
    if (!a) continue;
    const nlohmann::ordered_json line = prediction_json(*a, kind);
    out += line.dump();
    out += '\n';
  }
  std::cout << out;
  return 0;
}

}  // namespace pss::cli
