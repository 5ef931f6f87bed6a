// pss_stream_load: the streams' benchmark command (not a timed unit test). Against a running
// `pss serve` on loopback: --robots robots post syncs every --sync-period s (driving along the
// office corridor, each with a goal), --per-robot MJPEG viewers watch each robot (same camera,
// size and predictor, so each robot's viewers share one render per tick) for --seconds after a
// --warmup. A part is on time when it arrives within one period (1 / fps) of the robot time it
// shows (X-Timestamp; the clocks are the same machine's). Then, with --check-limit N, one stream
// more than the N already open must get a clean 503; with --check-stall, a client that asks for
// a stream and never reads must be dropped (pss_streams_active falls back) while the others
// keep streaming. Prints one JSON summary.
//
//   pss_stream_load --port 8080 [--robots 4] [--per-robot 8] [--fps 10] [--seconds 30]
//                   [--warmup 3] [--width 640 --height 480] [--camera follow]
//                   [--check-limit 32] [--check-stall 1]
#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "load/mjpeg_parser.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

struct Options {
  int port = 8080, robots = 4, per_robot = 8, width = 640, height = 480, check_limit = 0;
  bool check_stall = false;
  double fps = 10.0, seconds = 30.0, warmup = 3.0, sync_period = 3.0;
  std::string camera = "follow";
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--port")
      o.port = std::stoi(v);
    else if (k == "--robots")
      o.robots = std::stoi(v);
    else if (k == "--per-robot")
      o.per_robot = std::stoi(v);
    else if (k == "--width")
      o.width = std::stoi(v);
    else if (k == "--height")
      o.height = std::stoi(v);
    else if (k == "--fps")
      o.fps = std::stod(v);
    else if (k == "--seconds")
      o.seconds = std::stod(v);
    else if (k == "--warmup")
      o.warmup = std::stod(v);
    else if (k == "--sync-period")
      o.sync_period = std::stod(v);
    else if (k == "--camera")
      o.camera = v;
    else if (k == "--check-limit")
      o.check_limit = std::stoi(v);
    else if (k == "--check-stall")
      o.check_stall = v == "1";
    else {
      std::cerr << "pss_stream_load: unknown option " << k << "\n";
      std::exit(2);
    }
  }
  return o;
}

// robot i drives along the corridor (y = 0) at 0.5 m/s from x = 1 + 3i towards x = 14, then
// starts again
std::string sync_body(int i, double stamp, double t0, std::uint64_t seq) {
  const double x0 = 1.0 + 3.0 * i, span = 14.0 - x0;
  const double x = x0 + std::fmod(0.5 * (stamp - t0), span);
  std::ostringstream s;
  s.precision(17);
  s << R"({"stamp": )" << stamp << R"(, "seq": )" << seq << R"(, "pose": {"x": )" << x
    << R"(, "y": 0.0, "theta": 0.0}, "velocity": {"v": 0.5, "omega": 0.0}, )"
    << R"("goal": {"x": 14.5, "y": 0.0}})";
  return s.str();
}

double metric(httplib::Client& c, const std::string& name) {
  auto r = c.Get("/metrics");
  if (!r || r->status != 200) return -1.0;
  std::istringstream in(r->body);
  for (std::string line; std::getline(in, line);)
    if (line.rfind(name + " ", 0) == 0) return std::stod(line.substr(name.size() + 1));
  return -1.0;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  std::atomic<bool> stop{false};
  const double t0 = unix_now();

  // the robots' syncs
  std::thread syncs([&] {
    httplib::Client c("127.0.0.1", o.port);
    for (std::uint64_t seq = 1; !stop; ++seq) {
      const double stamp = unix_now();
      for (int i = 0; i < o.robots; ++i)
        c.Post(("/api/v1/robots/load-" + std::to_string(i) + "/sync").c_str(),
               sync_body(i, stamp, t0, seq), "application/json");
      for (double w = 0; w < o.sync_period && !stop; w += 0.05)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));

  // the viewers; parts are counted from the end of the warm-up
  const double period = 1.0 / o.fps;
  const double window_begin = unix_now() + o.warmup, window_end = window_begin + o.seconds;
  std::mutex mutex;
  std::vector<double> latencies;
  std::vector<double> on_time_by_stream;
  std::atomic<int> failed_streams{0}, parse_errors{0}, opened{0};
  std::vector<std::thread> viewers;
  for (int i = 0; i < o.robots; ++i) {
    for (int k = 0; k < o.per_robot; ++k) {
      viewers.emplace_back([&, i] {
        httplib::Client c("127.0.0.1", o.port);
        c.set_read_timeout(10, 0);
        pss::test::MjpegParser parser("pssframe");
        std::vector<double> mine;
        int on_time = 0;
        const std::string path =
            "/api/v1/robots/load-" + std::to_string(i) + "/stream.mjpeg?camera=" + o.camera +
            "&width=" + std::to_string(o.width) + "&height=" + std::to_string(o.height) +
            "&fps=" + std::to_string(o.fps);
        auto r = c.Get(
            path.c_str(),
            [&](const httplib::Response& res) {
              if (res.status == 200) ++opened;
              return res.status == 200;
            },
            [&](const char* data, std::size_t size) {
              const double arrived = unix_now();
              if (!parser.feed(data, size)) {
                ++parse_errors;
                return false;
              }
              for (const auto& part : parser.take()) {
                const double shown = std::stod(part.headers.at("x-timestamp"));
                if (shown < window_begin || shown >= window_end) continue;
                const double latency = arrived - shown;
                mine.push_back(latency);
                if (latency <= period) ++on_time;
              }
              return arrived < window_end + 1.0 && !stop;
            });
        if (!r && r.error() != httplib::Error::Canceled) ++failed_streams;
        const std::lock_guard lock(mutex);
        latencies.insert(latencies.end(), mine.begin(), mine.end());
        on_time_by_stream.push_back(on_time / (o.seconds * o.fps));
      });
    }
  }

  // a client that asks for a stream and never reads: dropped without holding the others up
  while (opened < o.robots * o.per_robot && unix_now() < window_begin)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  int stalled = -1;
  double stall_begin = 0.0, stall_before = -1.0, stall_peak = -1.0;
  if (o.check_stall) {
    httplib::Client c("127.0.0.1", o.port);
    stall_before = metric(c, "pss_streams_active");
    stalled = ::socket(AF_INET, SOCK_STREAM, 0);
    const int small = 4096;
    ::setsockopt(stalled, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(o.port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(stalled, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
      const std::string request =
          "GET /api/v1/robots/load-1/stream.mjpeg?width=" + std::to_string(o.width) +
          "&height=" + std::to_string(o.height) + "&fps=" + std::to_string(o.fps) +
          " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
      ::send(stalled, request.data(), request.size(), 0);
      stall_begin = unix_now();
      for (int i = 0; i < 50 && stall_peak <= stall_before; ++i) {
        stall_peak = metric(c, "pss_streams_active");
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    }
  }

  // one stream beyond the limit: a clean 503 with a JSON error
  nlohmann::ordered_json limit = nullptr;
  if (o.check_limit > 0) {
    httplib::Client c("127.0.0.1", o.port);
    // headers only: a stream that is (wrongly) opened must not keep this check waiting
    int status = -1;
    std::string retry_after, body;
    c.Get(
        "/api/v1/robots/load-0/stream.mjpeg?width=64&height=48",
        [&](const httplib::Response& res) {
          status = res.status;
          retry_after = res.get_header_value("Retry-After");
          return status != 200;
        },
        [&](const char* data, std::size_t size) {
          body.append(data, size);
          return true;
        });
    const bool json = nlohmann::json::parse(body, nullptr, false).contains("error");
    limit = {{"open", metric(c, "pss_streams_active")},
             {"status", status},
             {"retry_after", retry_after},
             {"json_error", json},
             {"body", body}};
  }

  // the stalled client: how long until the server drops it
  nlohmann::ordered_json stall = nullptr;
  if (o.check_stall) {
    httplib::Client c("127.0.0.1", o.port);
    double dropped_after = -1.0;
    while (stall_peak > stall_before && unix_now() - stall_begin < 60.0) {
      if (metric(c, "pss_streams_active") <= stall_before) {
        dropped_after = unix_now() - stall_begin;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ::close(stalled);
    stall = {{"streams_before", stall_before},
             {"streams_with_stalled", stall_peak},
             {"dropped_after_s", dropped_after}};
  }

  for (auto& v : viewers) v.join();
  stop = true;
  syncs.join();

  // the figures
  double expected = o.seconds * o.fps * o.robots * o.per_robot, on_time = 0;
  for (double f : on_time_by_stream) on_time += f * o.seconds * o.fps;
  nlohmann::ordered_json out = {
      {"streams", o.robots * o.per_robot},
      {"robots", o.robots},
      {"fps", o.fps},
      {"size", std::to_string(o.width) + "x" + std::to_string(o.height)},
      {"camera", o.camera},
      {"seconds", o.seconds},
      {"frames_expected", expected},
      {"frames_received", latencies.size()},
      {"frames_on_time", on_time},
      {"on_time_fraction", expected > 0 ? on_time / expected : 0.0},
      {"worst_stream_on_time_fraction",
       on_time_by_stream.empty()
           ? 0.0
           : *std::min_element(on_time_by_stream.begin(), on_time_by_stream.end())},
      {"latency_p50_ms", 1000 * percentile(latencies, 0.5)},
      {"latency_p95_ms", 1000 * percentile(latencies, 0.95)},
      {"latency_p99_ms", 1000 * percentile(latencies, 0.99)},
      {"failed_streams", failed_streams.load()},
      {"parse_errors", parse_errors.load()},
      {"beyond_limit", limit},
      {"stalled_client", stall},
  };
  httplib::Client c("127.0.0.1", o.port);
  out["server_renders"] = metric(c, "pss_stream_frames_rendered_total");
  out["server_frames_delivered"] = metric(c, "pss_stream_frames_delivered_total");
  std::cout << out.dump(2) << std::endl;
  return 0;
}
