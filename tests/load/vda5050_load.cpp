// pss_vda5050_load: the VDA 5050 bridge's benchmark command (not a timed unit test). Publishes
// the state messages of --agvs AGVs, each at --rate Hz (their phases spread evenly over the
// period), to a broker that a running `pss bridge vda5050 --trace` subscribes to, then reads
// the bridge's trace (one JSON line per sync the server answered, with the wall-clock time of
// the answer) and joins it with what was published on (robot, headerId). Prints one JSON
// summary: published, accepted, not answered, and the publish -> sync-accepted latency p50, p90,
// p99 and max in ms. Publisher and bridge must share a clock (one machine).
//
//   pss_vda5050_load --mqtt mqtt://127.0.0.1:1883 --trace TRACE.jsonl [--agvs 1000] [--rate 1]
//                    [--duration 30] [--settle 5]
// tests/load/run_vda5050_load.sh starts the broker, the server and the bridge around it.
#include <mosquitto.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace {

double unix_now() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string iso8601(double t) {
  const auto whole = static_cast<std::time_t>(t);
  std::tm tm{};
  gmtime_r(&whole, &tm);
  char date[40], out[64];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%S", &tm);
  std::snprintf(out, sizeof out, "%s.%06dZ", date,
                std::min(999999, static_cast<int>((t - static_cast<double>(whole)) * 1e6)));
  return out;
}

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

[[noreturn]] void usage(const std::string& why) {
  std::cerr << "pss_vda5050_load: " << why
            << "\nusage: pss_vda5050_load --mqtt mqtt://HOST:PORT --trace FILE [--agvs 1000] "
               "[--rate 1] [--duration 30] [--settle 5]\n";
  std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
  std::string host = "127.0.0.1", trace;
  int port = 1883, agvs = 1000;
  double rate = 1.0, duration = 30.0, settle = 5.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) usage(a + ": missing value");
    const std::string v = argv[++i];
    if (a == "--mqtt") {
      const auto colon = v.rfind(':');
      if (v.rfind("mqtt://", 0) != 0 || colon < 7) usage("--mqtt: expected mqtt://HOST:PORT");
      host = v.substr(7, colon - 7);
      port = std::stoi(v.substr(colon + 1));
    } else if (a == "--trace") {
      trace = v;
    } else if (a == "--agvs") {
      agvs = std::stoi(v);
    } else if (a == "--rate") {
      rate = std::stod(v);
    } else if (a == "--duration") {
      duration = std::stod(v);
    } else if (a == "--settle") {
      settle = std::stod(v);
    } else {
      usage("unknown option " + a);
    }
  }
  if (trace.empty()) usage("--trace is required");
  if (agvs < 1 || !(rate > 0.0) || !(duration > 0.0)) usage("bad --agvs, --rate or --duration");

  // the publisher
  mosquitto_lib_init();
  mosquitto* client = mosquitto_new("pss-vda5050-load", true, nullptr);
  mosquitto_int_option(client, MOSQ_OPT_TCP_NODELAY, 1);
  if (mosquitto_connect(client, host.c_str(), port, 60) != MOSQ_ERR_SUCCESS) {
    std::cerr << "pss_vda5050_load: cannot connect to " << host << ":" << port << "\n";
    return 1;
  }
  mosquitto_loop_start(client);

  // every AGV at `rate`, AGV k at phase k / agvs of the period; each message's publish time kept
  const double period = 1.0 / rate;
  const double start = unix_now() + 0.5;
  const auto rounds = static_cast<long>(std::floor(duration * rate));
  std::map<std::pair<std::string, long>, double> published;  // (robot, headerId) -> time
  for (long r = 0; r < rounds; ++r) {
    for (int k = 0; k < agvs; ++k) {
      const double due = start + static_cast<double>(r) * period + period * k / agvs;
      const double wait = due - unix_now();
      if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
      const std::string serial = "agv" + std::to_string(k);
      const double t = unix_now();
      const nlohmann::json state = {
          {"headerId", r},
          {"timestamp", iso8601(t)},
          {"version", "2.0.0"},
          {"manufacturer", "load"},
          {"serialNumber", serial},
          {"orderId", "o"},
          {"orderUpdateId", 0},
          {"lastNodeId", "n"},
          {"lastNodeSequenceId", 0},
          {"driving", true},
          {"nodeStates",
           {{{"nodeId", "g"}, {"sequenceId", 2}, {"nodePosition", {{"x", 8.0}, {"y", 2.0}}}}}},
          {"agvPosition",
           {{"x", 1.0 + (k % 40) * 0.2},
            {"y", 1.0 + (k / 40) * 0.1},
            {"theta", 0.0},
            {"positionInitialized", true}}},
          {"velocity", {{"vx", 0.3}, {"omega", 0.0}}}};
      const std::string payload = state.dump();
      const std::string topic = "uagv/v2/load/" + serial + "/state";
      published[{"load-" + serial, r}] = t;
      mosquitto_publish(client, nullptr, topic.c_str(), static_cast<int>(payload.size()),
                        payload.data(), 0, false);
    }
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(settle));
  mosquitto_disconnect(client);
  mosquitto_loop_stop(client, false);
  mosquitto_destroy(client);

  // the bridge's answers, joined with what was published
  std::ifstream in(trace);
  std::vector<double> latency_ms;
  std::size_t accepted = 0, other = 0;
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_object() || j.value("event", "") != "sync" || !j.contains("seq")) continue;
    const auto it = published.find({j["robot"].get<std::string>(), j["seq"].get<long>()});
    if (it == published.end()) continue;
    if (!j.value("accepted", false)) {
      ++other;
      continue;
    }
    ++accepted;
    latency_ms.push_back(1000.0 * (j["t"].get<double>() - it->second));
  }
  const nlohmann::ordered_json report = {
      {"agvs", agvs},
      {"rate_hz", rate},
      {"duration_s", duration},
      {"published", published.size()},
      {"accepted", accepted},
      {"answered_not_accepted", other},
      {"not_answered", published.size() - accepted - other},
      {"latency_ms",
       {{"p50", quantile(latency_ms, 0.5)},
        {"p90", quantile(latency_ms, 0.9)},
        {"p99", quantile(latency_ms, 0.99)},
        {"max",
         latency_ms.empty() ? 0.0 : *std::max_element(latency_ms.begin(), latency_ms.end())}}}};
  std::cout << report.dump(2) << "\n";
  return accepted == published.size() ? 0 : 1;
}
