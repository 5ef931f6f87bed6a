// pss_foxglove_load: the Foxglove server's benchmark command (not a timed unit test). Against a
// running `pss serve --foxglove-port` on loopback: --robots robots post syncs every 2 s over HTTP
// (driving to and fro along the office's corridor, each with its goal); first the server's CPU
// is measured for --idle s with no Foxglove client, then --clients clients connect (Boost.Beast,
// one I/O thread), each subscribing as Foxglove's 3D panel does to /map, /tf and every robot's
// scene and pose, and after a --warmup every message is timed for --seconds.
//
// A message is on time when it is received within 50 ms of its tick: its stamp (the header's
// nanoseconds, the server's robot clock, which is this machine's Unix time) to its arrival here.
// The share on time is of the messages due (ticks x subscriptions x clients), so a skipped tick
// counts as late. The send latency is the server's own, from a message queued for a client until
// its frame is written (pss_foxglove_send_seconds in /metrics, read before and after the window),
// and beside it the same from the message's tick, its prediction included
// (pss_foxglove_tick_seconds). The CPU is
// the server's (/proc/PID/stat, --pid) with the clients minus without. With --example FILE the
// first message of each channel one client received is written there. Prints one JSON summary.
//
//   pss_foxglove_load --http-port 8080 --foxglove-port 8765 --pid PID [--robots 10]
//                     [--clients 16] [--rate 10] [--idle 10] [--warmup 3] [--seconds 30]
//                     [--example FILE]
#include <httplib.h>
#include <unistd.h>

// <utility> before asio: Boost 1.74's awaitable.hpp uses std::exchange without including it
// clang-format off
#include <utility>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
// clang-format on

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Clock = std::chrono::steady_clock;

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

struct Options {
  int http_port = 8080, foxglove_port = 8765, robots = 10, clients = 16;
  long pid = 0;
  double rate = 10.0, idle = 10.0, warmup = 3.0, seconds = 30.0;
  std::string example;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--http-port")
      o.http_port = std::stoi(v);
    else if (k == "--foxglove-port")
      o.foxglove_port = std::stoi(v);
    else if (k == "--pid")
      o.pid = std::stol(v);
    else if (k == "--robots")
      o.robots = std::stoi(v);
    else if (k == "--clients")
      o.clients = std::stoi(v);
    else if (k == "--rate")
      o.rate = std::stod(v);
    else if (k == "--idle")
      o.idle = std::stod(v);
    else if (k == "--warmup")
      o.warmup = std::stod(v);
    else if (k == "--seconds")
      o.seconds = std::stod(v);
    else if (k == "--example")
      o.example = v;
    else
      throw std::runtime_error("unknown option " + k);
  }
  if (o.pid <= 0) throw std::runtime_error("--pid: the server's process id is needed (its CPU)");
  return o;
}

// the server's user + system CPU seconds
double cpu_seconds(long pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = stat.rfind(')');
  if (close == std::string::npos) return -1.0;
  std::istringstream fields(stat.substr(close + 2));
  std::string f;
  double utime = 0, stime = 0;
  for (int i = 3; fields >> f; ++i) {
    if (i == 14) utime = std::stod(f);
    if (i == 15) {
      stime = std::stod(f);
      break;
    }
  }
  return (utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

// robot k drives to and fro along the corridor (y = 0) between x0 and x0 + 5 m at 0.4 m/s
struct Route {
  double x0;
  double at(double t, double& v, double& goal) const {
    const double period = 2 * 5.0 / 0.4, phase = std::fmod(t, period);
    const bool out = phase < period / 2;
    v = 0.4;
    goal = out ? x0 + 5.0 : x0;
    return out ? x0 + 0.4 * phase : x0 + 5.0 - 0.4 * (phase - period / 2);
  }
};

void post_syncs(int port, int robots, double t) {
  httplib::Client c("127.0.0.1", port);
  for (int k = 0; k < robots; ++k) {
    const Route r{2.0 + 2.5 * (k % 10)};
    double v = 0, goal = 0;
    const double x = r.at(t + 7.0 * k, v, goal);
    const double theta = goal > x ? 0.0 : M_PI;
    std::ostringstream s;
    s.precision(17);
    s << R"({"stamp": )" << t << R"(, "pose": {"x": )" << x << R"(, "y": 0.0, "theta": )" << theta
      << R"(}, "velocity": {"v": )" << v << R"(, "omega": 0.0}, "goal": {"x": )" << goal
      << R"(, "y": 0.0}})";
    c.Post(("/api/v1/robots/load" + std::to_string(k) + "/sync").c_str(), s.str(),
           "application/json");
  }
}

// the cumulative counts of pss_foxglove_send_seconds and pss_foxglove_tick_seconds by bucket bound
// ("send 0.02", "tick +Inf", ...), and the skip counters
std::map<std::string, double> send_histogram(int port) {
  std::map<std::string, double> out;
  httplib::Client c("127.0.0.1", port);
  const auto r = c.Get("/metrics");
  if (!r) return out;
  std::istringstream in(r->body);
  for (std::string line; std::getline(in, line);) {
    for (const std::string kind : {"send", "tick"}) {
      const std::string head = "pss_foxglove_" + kind + "_seconds_bucket{le=\"";
      if (line.rfind(head, 0) != 0) continue;
      const auto q = line.find('"', head.size());
      out[kind + " " + line.substr(head.size(), q - head.size())] =
          std::stod(line.substr(line.rfind(' ') + 1));
    }
    for (const char* name : {"pss_foxglove_messages_skipped_total",
                             "pss_foxglove_ticks_skipped_total", "pss_foxglove_clients"})
      if (line.rfind(std::string(name) + " ", 0) == 0)
        out[name] = std::stod(line.substr(line.rfind(' ') + 1));
  }
  return out;
}

struct Stats {
  std::mutex mutex;
  bool measuring = false;
  std::vector<double> latencies;  // s, stamp -> received, of the messages in the window
  std::uint64_t messages = 0, errors = 0;
  nlohmann::ordered_json example = nlohmann::ordered_json::object();
};

// one Foxglove client: subscribes as the 3D panel does and times every message
class Client : public std::enable_shared_from_this<Client> {
 public:
  Client(asio::io_context& io, Stats& stats, int robots, bool keep_example)
      : ws_(io), stats_(stats), robots_(robots), keep_example_(keep_example) {}

  bool connect(int port) {
    beast::error_code ec;
    ws_.next_layer().connect(
        {asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)}, ec);
    if (ec) return false;
    ws_.set_option(websocket::stream_base::decorator([](websocket::request_type& req) {
      req.set(beast::http::field::sec_websocket_protocol, "foxglove.websocket.v1");
    }));
    ws_.read_message_max(16u << 20);
    ws_.handshake("127.0.0.1", "/", ec);
    if (ec) return false;
    // the channels: every robot's before subscribing
    std::map<std::string, std::uint32_t> channels;
    while (channels.size() < static_cast<std::size_t>(2 + 3 * robots_)) {
      beast::flat_buffer b;
      ws_.read(b, ec);
      if (ec) return false;
      if (ws_.got_binary()) continue;
      const auto j = nlohmann::json::parse(beast::buffers_to_string(b.data()), nullptr, false);
      if (j.is_object() && j["op"] == "advertise")
        for (const auto& c : j["channels"]) channels[c["topic"]] = c["id"];
    }
    nlohmann::json subs = nlohmann::json::array();
    std::uint32_t id = 0;
    for (const auto& [topic, channel] : channels) {
      if (topic.size() > 5 && topic.substr(topic.size() - 5) == "/sync") continue;
      topics_[id] = topic;
      subs.push_back({{"id", id++}, {"channelId", channel}});
    }
    ws_.write(asio::buffer(nlohmann::json{{"op", "subscribe"}, {"subscriptions", subs}}.dump()),
              ec);
    return !ec;
  }
  void start() { read(); }

 private:
  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->on_read(ec);
    });
  }
  void on_read(beast::error_code ec) {
    if (ec) {
      const std::lock_guard lock(stats_.mutex);
      ++stats_.errors;
      return;
    }
    const double now = unix_now();
    const std::string bytes = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    if (ws_.got_binary() && bytes.size() >= 13 && bytes[0] == 0x01) {
      std::uint64_t ns = 0;
      for (int i = 0; i < 8; ++i)
        ns |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[5 + i])) << (8 * i);
      std::uint32_t sub = 0;
      for (int i = 0; i < 4; ++i)
        sub |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[1 + i])) << (8 * i);
      const std::lock_guard lock(stats_.mutex);
      const std::string& topic = topics_[sub];
      if (keep_example_ && !stats_.example.contains(topic) && topic != "/map")
        stats_.example[topic] = nlohmann::ordered_json::parse(bytes.substr(13));
      if (stats_.measuring && topic != "/map") {
        ++stats_.messages;
        stats_.latencies.push_back(now - static_cast<double>(ns) / 1e9);
      }
    }
    read();
  }

  websocket::stream<tcp::socket> ws_;
  beast::flat_buffer buffer_;
  Stats& stats_;
  int robots_;
  bool keep_example_;
  std::map<std::uint32_t, std::string> topics_;
};

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  try {
    o = parse(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "pss_foxglove_load: " << e.what() << "\n";
    return 2;
  }
  // the robots post every 2 s, from now to the end
  std::atomic<bool> stop{false};
  post_syncs(o.http_port, o.robots, unix_now());
  std::thread poster([&] {
    while (!stop) {
      for (int i = 0; i < 20 && !stop; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (!stop) post_syncs(o.http_port, o.robots, unix_now());
    }
  });

  // 1. the server's CPU with no Foxglove client
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const double idle0 = cpu_seconds(o.pid);
  std::this_thread::sleep_for(std::chrono::duration<double>(o.idle));
  const double idle_cpu = (cpu_seconds(o.pid) - idle0) / o.idle;

  // 2. the clients, then the window
  asio::io_context io;
  Stats stats;
  std::vector<std::shared_ptr<Client>> clients;
  for (int i = 0; i < o.clients; ++i) {
    auto c = std::make_shared<Client>(io, stats, o.robots, i == 0 && !o.example.empty());
    if (!c->connect(o.foxglove_port)) {
      std::cerr << "pss_foxglove_load: client " << i << " could not connect and subscribe\n";
      stop = true;
      poster.join();
      return 1;
    }
    clients.push_back(c);
  }
  for (auto& c : clients) c->start();
  std::thread reader([&] { io.run(); });
  std::this_thread::sleep_for(std::chrono::duration<double>(o.warmup));
  const auto before = send_histogram(o.http_port);
  const double cpu0 = cpu_seconds(o.pid);
  const auto t0 = Clock::now();
  {
    const std::lock_guard lock(stats.mutex);
    stats.measuring = true;
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(o.seconds));
  {
    const std::lock_guard lock(stats.mutex);
    stats.measuring = false;
  }
  const double window = std::chrono::duration<double>(Clock::now() - t0).count();
  const double busy_cpu = (cpu_seconds(o.pid) - cpu0) / window;
  const auto after = send_histogram(o.http_port);
  stop = true;
  poster.join();
  io.stop();
  reader.join();

  // 3. the figures
  const std::lock_guard lock(stats.mutex);
  const double due = std::floor(window * o.rate) * 3.0 * o.robots * o.clients;
  std::size_t on_time = 0;
  for (const double l : stats.latencies) on_time += l <= 0.050 ? 1 : 0;
  const auto sent = [&](const std::string& le) { return after.at(le) - before.at(le); };
  const double total = sent("send +Inf");
  nlohmann::ordered_json out = {
      {"robots", o.robots},
      {"clients", o.clients},
      {"rate", o.rate},
      {"window_s", window},
      {"messages_due", due},
      {"messages_received", stats.messages},
      {"on_time_share", due > 0 ? std::min(1.0, static_cast<double>(on_time) / due) : 0.0},
      {"latency_p50_ms", 1e3 * quantile(stats.latencies, 0.50)},
      {"latency_p99_ms", 1e3 * quantile(stats.latencies, 0.99)},
      {"latency_max_ms", 1e3 * quantile(stats.latencies, 1.0)},
      {"send_within_5ms", total > 0 ? sent("send 0.005") / total : 0.0},
      {"send_within_10ms", total > 0 ? sent("send 0.01") / total : 0.0},
      {"send_within_20ms", total > 0 ? sent("send 0.02") / total : 0.0},
      {"tick_within_20ms", total > 0 ? sent("tick 0.02") / total : 0.0},
      {"tick_within_50ms", total > 0 ? sent("tick 0.05") / total : 0.0},
      {"send_frames", total},
      {"skipped_messages", after.at("pss_foxglove_messages_skipped_total") -
                               before.at("pss_foxglove_messages_skipped_total")},
      {"skipped_ticks", after.at("pss_foxglove_ticks_skipped_total") -
                            before.at("pss_foxglove_ticks_skipped_total")},
      {"server_cpu_idle", idle_cpu},
      {"server_cpu_clients", busy_cpu},
      {"server_cpu_difference", busy_cpu - idle_cpu},
      {"client_errors", stats.errors}};
  std::cout << out.dump() << std::endl;
  if (!o.example.empty()) std::ofstream(o.example) << stats.example.dump(2) << "\n";
  return 0;
}
