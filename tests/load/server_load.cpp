// pss_load: the service's load test (not a timed unit test). Drives a running `pss serve` over
// loopback: --clients viewers polling frame.png back to back (each watches one of --watched
// robots) while --robots robots post syncs at --rate Hz over HTTP; samples the server's RSS
// from /proc/PID/status. Prints one JSON summary: frames served, 503s, errors, distinct frames
// per second, p50/p99/p99.9/max latency, syncs sent/accepted (each robot's count checked against
// /api/v1/robots at the end), syncs per second and their p50/p99 latency, and the RSS samples.
// --port may be nginx in front of replicas (deploy/local-cluster.sh); --rate above what the
// posters manage (e.g. 100000) posts back to back: the sync throughput. With --report S it also
// prints, every S seconds, one JSON line of the figures so far (for a soak: RSS, p99 and errors as
// they go). With --t S the viewers ask for the frame at the explicit time S s after their robot's
// first sync (one picture until the next sync: after the first request it comes from the frame
// cache), with --rate 0 no sync follows the first, and with --format jpg they poll frame.jpg: the
// cost of serving a frame already drawn. With --pid it also reports the CPU seconds the server
// used during the run and per frame served, and the tool's own (they may share the cores);
// --cpu-pids P,P.. adds the CPU seconds of other processes (nginx's workers in front).
//
//   pss_load --port 8080 --pid PID [--clients 16] [--duration 60] [--robots 100] [--rate 10]
//            [--watched 4] [--width 640 --height 480] [--area X0,Y0,X1,Y1] [--seed 1]
//            (poses and goals drawn in --area; default: the world's area, 1 m inside)
//            [--state-sweep 1]   (also ask every robot's PSS state in turn, so each plans)
//            [--report S] [--posters 4]  (threads posting the syncs)
//            [--t S] [--format png|jpg]      (explicit-t frames; frame.jpg instead of frame.png)
//            [--cpu-pids P,P..]
#include <httplib.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pss/predictor/rng.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

double rss_mib(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1.0;
}

// CPU seconds (user + system) the process has used, from /proc/PID/stat; -1 when unreadable
double cpu_seconds(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t close = text.rfind(')');  // the command name may hold spaces
  if (close == std::string::npos) return -1.0;
  std::istringstream fields(text.substr(close + 2));
  std::string field;
  double ticks = 0.0;
  for (int k = 3; k <= 15 && fields >> field; ++k)  // fields 14 and 15: utime, stime
    if (k >= 14) ticks += std::stod(field);
  return ticks / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

// this process's CPU seconds (user + system)
double own_cpu_seconds() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Options {
  int port = 8080, pid = 0, clients = 16, robots = 100, watched = 4, width = 640, height = 480;
  int posters = 4;           // threads posting the syncs, each for its share of the robots
  bool state_sweep = false;  // one more thread asking every robot's PSS state in turn
  double duration = 60.0, rate = 10.0, report = 0.0;  // rate 0: only the first sync
  std::optional<double> t;        // viewers ask for the frame at their robot's first stamp + t
  std::string format = "png";     // frame.png or frame.jpg
  std::vector<int> cpu_pids;      // other processes whose CPU time is reported
  double area[4] = {0, 0, 0, 0};  // none given: the world's area from /healthz, 1 m in
  std::uint64_t seed = 1;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--port")
      o.port = std::stoi(v);
    else if (k == "--pid")
      o.pid = std::stoi(v);
    else if (k == "--clients")
      o.clients = std::stoi(v);
    else if (k == "--robots")
      o.robots = std::stoi(v);
    else if (k == "--watched")
      o.watched = std::stoi(v);
    else if (k == "--width")
      o.width = std::stoi(v);
    else if (k == "--height")
      o.height = std::stoi(v);
    else if (k == "--duration")
      o.duration = std::stod(v);
    else if (k == "--posters")
      o.posters = std::max(1, std::stoi(v));
    else if (k == "--rate")
      o.rate = std::stod(v);
    else if (k == "--seed")
      o.seed = std::stoull(v);
    else if (k == "--report")
      o.report = std::stod(v);
    else if (k == "--cpu-pids") {
      std::stringstream list(v);
      for (std::string pid; std::getline(list, pid, ',');)
        if (!pid.empty()) o.cpu_pids.push_back(std::stoi(pid));
    } else if (k == "--t")
      o.t = std::stod(v);
    else if (k == "--format") {
      if (v != "png" && v != "jpg") throw std::runtime_error("--format: png or jpg");
      o.format = v;
    } else if (k == "--state-sweep")
      o.state_sweep = v == "1";
    else if (k == "--area") {
      std::sscanf(v.c_str(), "%lf,%lf,%lf,%lf", &o.area[0], &o.area[1], &o.area[2], &o.area[3]);
    } else {
      throw std::runtime_error("unknown option " + k);
    }
  }
  return o;
}

struct Robot {
  std::string id;
  double x, y, theta, gx, gy;
  double first_stamp = 0.0;  // of its first sync (--t counts from it)
  std::uint64_t sent = 0;
};

std::string sync_body(const Robot& r, double stamp, std::uint64_t seq) {
  nlohmann::json j = {{"stamp", stamp},
                      {"seq", seq},
                      {"pose", {{"x", r.x}, {"y", r.y}, {"theta", r.theta}}},
                      {"velocity", {{"v", 0.3}, {"omega", 0.0}}},
                      {"goal", {{"x", r.gx}, {"y", r.gy}}}};
  return j.dump();
}

}  // namespace

int main(int argc, char** argv) {
  Options o = parse(argc, argv);
  if (o.area[2] <= o.area[0] || o.area[3] <= o.area[1]) {
    // the world's rectangle, a metre inside its edges, where poses and goals are accepted
    httplib::Client c("127.0.0.1", o.port);
    auto res = c.Get("/healthz");
    if (!res || res->status != 200) {
      std::cerr << "pss_load: no /healthz on port " << o.port << "\n";
      return 1;
    }
    const auto area = nlohmann::json::parse(res->body)["area"];
    for (int k = 0; k < 4; ++k) o.area[k] = area[k].get<double>() + (k < 2 ? 1.0 : -1.0);
  }
  pss::Rng rng(o.seed);
  std::vector<Robot> robots(static_cast<std::size_t>(o.robots));
  for (int i = 0; i < o.robots; ++i) {
    auto& r = robots[static_cast<std::size_t>(i)];
    r.id = "load" + std::to_string(i);
    r.x = rng.uniform(o.area[0], o.area[2]);
    r.y = rng.uniform(o.area[1], o.area[3]);
    r.theta = rng.uniform(-3.14, 3.14);
    r.gx = rng.uniform(o.area[0], o.area[2]);  // each its own goal
    r.gy = rng.uniform(o.area[1], o.area[3]);
  }

  // one first sync each, so that viewers have something to look at
  {
    httplib::Client c("127.0.0.1", o.port);
    for (auto& r : robots) {
      r.first_stamp = unix_now();
      auto res = c.Post(("/api/v1/robots/" + r.id + "/sync").c_str(),
                        sync_body(r, r.first_stamp, r.sent), "application/json");
      if (!res || res->status != 200) {
        std::cerr << "pss_load: first sync of " << r.id
                  << " failed: " << (res ? res->body : httplib::to_string(res.error())) << "\n";
        return 1;
      }
      ++r.sent;
    }
  }

  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> ok{0}, busy{0}, errors{0}, sync_errors{0}, sync_stale{0}, bytes{0};
  std::mutex mutex;
  std::vector<double> latencies, sync_latencies;
  std::set<std::string> etags;

  // syncs: o.posters posting threads, each for its share of the robots, at the rate (none at 0)
  std::vector<std::thread> threads;
  for (int p = 0; o.rate > 0.0 && p < o.posters; ++p) {
    threads.emplace_back([&, p] {
      httplib::Client c("127.0.0.1", o.port);
      c.set_keep_alive(true);
      c.set_tcp_nodelay(true);
      auto next = Clock::now();
      while (!stop) {
        next += std::chrono::duration_cast<Clock::duration>(
            std::chrono::duration<double>(1.0 / o.rate));
        for (std::size_t i = static_cast<std::size_t>(p); i < robots.size();
             i += static_cast<std::size_t>(o.posters)) {
          auto& r = robots[i];
          const auto t0 = Clock::now();
          auto res = c.Post(("/api/v1/robots/" + r.id + "/sync").c_str(),
                            sync_body(r, unix_now(), r.sent), "application/json");
          {
            const std::lock_guard lock(mutex);
            sync_latencies.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
          }
          if (!res || res->status != 200) {
            ++sync_errors;
          } else if (res->body.find("\"accepted\":true") == std::string::npos) {
            ++sync_stale;
          }
          ++r.sent;
        }
        std::this_thread::sleep_until(next);
      }
    });
  }

  // viewers
  const auto others_cpu = [&] {
    double sum = 0.0;
    for (const int pid : o.cpu_pids) sum += std::max(0.0, cpu_seconds(pid));
    return sum;
  };
  const double server_cpu0 = o.pid > 0 ? cpu_seconds(o.pid) : -1.0, own_cpu0 = own_cpu_seconds();
  const double others_cpu0 = others_cpu();
  const auto start = Clock::now();
  for (int v = 0; v < o.clients; ++v) {
    threads.emplace_back([&, v] {
      httplib::Client c("127.0.0.1", o.port);
      c.set_read_timeout(60, 0);
      c.set_keep_alive(true);
      c.set_tcp_nodelay(true);
      const Robot& r = robots[static_cast<std::size_t>(v % o.watched)];
      std::ostringstream path_text;
      path_text.precision(17);
      path_text << "/api/v1/robots/" << r.id << "/frame." << o.format << "?width=" << o.width
                << "&height=" << o.height;
      if (o.t) path_text << "&t=" << r.first_stamp + *o.t;
      const std::string path = path_text.str();
      while (!stop) {
        const auto t0 = Clock::now();
        auto res = c.Get(path.c_str());
        const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
        if (res && res->status == 200) {
          ++ok;
          bytes += res->body.size();
          const std::lock_guard lock(mutex);
          latencies.push_back(dt);
          etags.insert(res->get_header_value("ETag"));
        } else if (res && res->status == 503) {
          ++busy;
          std::this_thread::sleep_for(std::chrono::milliseconds(50));
        } else {
          ++errors;
        }
      }
    });
  }

  std::atomic<std::uint64_t> states{0}, state_errors{0};
  if (o.state_sweep) {
    threads.emplace_back([&] {
      httplib::Client c("127.0.0.1", o.port);
      c.set_keep_alive(true);
      c.set_tcp_nodelay(true);
      c.set_read_timeout(60, 0);
      for (std::size_t i = 0; !stop; i = (i + 1) % robots.size()) {
        auto res = c.Get(("/api/v1/robots/" + robots[i].id + "/state").c_str());
        ++(res && res->status == 200 ? states : state_errors);
      }
    });
  }

  // RSS every 5 s; a report line every o.report s (p99 over the frames since the last one)
  const auto quantile_of = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
  };
  const auto p99_of = [&](std::vector<double> v) { return quantile_of(std::move(v), 0.99); };
  nlohmann::json rss = nlohmann::json::array();
  std::size_t reported = 0;
  double next_report = o.report;
  while (std::chrono::duration<double>(Clock::now() - start).count() < o.duration) {
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    if (o.pid > 0) rss.push_back({{"t", std::round(elapsed)}, {"mib", rss_mib(o.pid)}});
    if (o.report > 0.0 && elapsed >= next_report) {
      std::vector<double> recent;
      std::size_t distinct = 0;
      {
        const std::lock_guard lock(mutex);
        recent.assign(latencies.begin() + static_cast<std::ptrdiff_t>(reported), latencies.end());
        reported = latencies.size();
        distinct = etags.size();
      }
      std::cout << nlohmann::json{{"t", std::round(elapsed)},
                                  {"rss_mib", o.pid > 0 ? rss_mib(o.pid) : -1.0},
                                  {"frames", recent.size()},
                                  {"p99_ms", 1000 * p99_of(recent)},
                                  {"distinct_frames", distinct},
                                  {"errors", errors.load() + sync_errors.load()},
                                  {"frames_503", busy.load()}}
                       .dump()
                << std::endl;
      next_report += o.report;
    }
    std::this_thread::sleep_for(std::chrono::seconds(o.report > 0.0 && o.report < 5.0 ? 1 : 5));
  }
  stop = true;
  for (auto& t : threads) t.join();
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  const double server_cpu = o.pid > 0 ? cpu_seconds(o.pid) - server_cpu0 : -1.0;
  const double own_cpu = own_cpu_seconds() - own_cpu0, others = others_cpu() - others_cpu0;
  if (o.pid > 0) rss.push_back({{"t", std::round(elapsed)}, {"mib", rss_mib(o.pid)}});

  // every sync sent should have been kept
  std::uint64_t sent = 0, lost = 0;
  {
    httplib::Client c("127.0.0.1", o.port);
    auto res = c.Get("/api/v1/robots");
    const auto j = nlohmann::json::parse(res ? res->body : "{}", nullptr, false);
    std::map<std::string, std::uint64_t> accepted;
    if (j.is_object() && j.contains("robots"))
      for (const auto& r : j["robots"]) accepted[r["id"]] = r["accepted"].get<std::uint64_t>();
    for (const auto& r : robots) {
      sent += r.sent;
      const std::uint64_t a = accepted.count(r.id) ? accepted[r.id] : 0;
      if (a < r.sent) lost += r.sent - a;
    }
  }

  std::sort(latencies.begin(), latencies.end());
  const auto pct = [&](double q) {
    return latencies.empty() ? 0.0
                             : latencies[std::min(latencies.size() - 1,
                                                  static_cast<std::size_t>(q * latencies.size()))];
  };
  const double total = static_cast<double>(ok + busy + errors);
  nlohmann::ordered_json out = {
      {"seconds", elapsed},
      {"clients", o.clients},
      {"frames_ok", ok.load()},
      {"frames_503", busy.load()},
      {"errors", errors.load()},
      {"share_503", total > 0 ? static_cast<double>(busy) / total : 0.0},
      {"frames_per_s", static_cast<double>(ok) / elapsed},
      {"distinct_frames_per_s", static_cast<double>(etags.size()) / elapsed},
      {"bytes_per_frame", ok > 0 ? static_cast<double>(bytes) / static_cast<double>(ok) : 0.0},
      {"p50_ms", 1000 * pct(0.50)},
      {"p99_ms", 1000 * pct(0.99)},
      {"p999_ms", 1000 * pct(0.999)},
      {"max_ms", latencies.empty() ? 0.0 : 1000 * latencies.back()},
      {"states", states.load()},
      {"state_errors", state_errors.load()},
      {"syncs_per_s", static_cast<double>(sync_latencies.size()) / elapsed},
      {"sync_p50_ms", 1000 * quantile_of(sync_latencies, 0.50)},
      {"sync_p99_ms", 1000 * p99_of(sync_latencies)},
      {"syncs_sent", sent},
      {"syncs_not_kept", lost},
      {"sync_errors", sync_errors.load()},
      {"syncs_stale", sync_stale.load()},
      {"server_cpu_s", server_cpu},
      {"server_cpu_us_per_frame",
       server_cpu >= 0.0 && ok > 0 ? 1e6 * server_cpu / static_cast<double>(ok) : -1.0},
      {"frames_per_server_core_s", server_cpu > 0.0 ? static_cast<double>(ok) / server_cpu : -1.0},
      {"load_tool_cpu_s", own_cpu},
      {"cpu_pids_s", others},
      {"rss_mib", rss}};
  std::cout << out.dump(2) << "\n";
  return errors == 0 && lost == 0 && sync_errors == 0 ? 0 : 1;
}
