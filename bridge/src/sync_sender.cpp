#include "pss/bridge/sync_sender.hpp"

#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

// after Eigen (sync_message.hpp): <resolv.h>, which cpp-httplib includes, defines a macro _res
// that Eigen uses as a name
#include <httplib.h>

namespace pss::bridge {

namespace {

int parse_port(std::string_view text, const std::string& what) {
  int port = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), port);
  if (ec != std::errc() || end != text.data() + text.size() || port < 1 || port > 65535)
    throw Error(what + ": port '" + std::string(text) + "' is not a number in 1..65535");
  return port;
}

}  // namespace

ServerUrl parse_server_url(std::string_view url) {
  const std::string what = "--server " + std::string(url);
  constexpr std::string_view kScheme = "http://";
  if (url.rfind("https://", 0) == 0)
    throw Error(what + ": https is not supported (put a TLS proxy in front, or use http://)");
  if (url.rfind(kScheme, 0) != 0) throw Error(what + ": expected http://HOST[:PORT][/PREFIX]");
  std::string_view rest = url.substr(kScheme.size());
  const std::size_t slash = rest.find('/');
  std::string_view authority = rest.substr(0, slash);
  ServerUrl out;
  if (slash != std::string_view::npos) {
    out.prefix = std::string(rest.substr(slash));
    while (!out.prefix.empty() && out.prefix.back() == '/') out.prefix.pop_back();
  }
  if (authority.empty()) throw Error(what + ": no host");
  // [v6]:port, host:port or host
  if (authority.front() == '[') {
    const std::size_t close = authority.find(']');
    if (close == std::string_view::npos) throw Error(what + ": unclosed '['");
    out.host = std::string(authority.substr(1, close - 1));
    authority.remove_prefix(close + 1);
    if (!authority.empty()) {
      if (authority.front() != ':') throw Error(what + ": expected ':PORT' after ']'");
      out.port = parse_port(authority.substr(1), what);
    }
  } else if (const std::size_t colon = authority.rfind(':'); colon != std::string_view::npos) {
    out.host = std::string(authority.substr(0, colon));
    out.port = parse_port(authority.substr(colon + 1), what);
  } else {
    out.host = std::string(authority);
  }
  if (out.host.empty()) throw Error(what + ": no host");
  return out;
}

UdpTarget parse_udp_target(std::string_view text) {
  const std::string what = "--udp " + std::string(text);
  const std::size_t colon = text.rfind(':');
  if (colon == std::string_view::npos || colon == 0) throw Error(what + ": expected HOST:PORT");
  UdpTarget t;
  t.host = std::string(text.substr(0, colon));
  if (t.host.size() >= 2 && t.host.front() == '[' && t.host.back() == ']')
    t.host = t.host.substr(1, t.host.size() - 2);
  t.port = parse_port(text.substr(colon + 1), what);
  return t;
}

// ---------------------------------------------------------------------------------------------

struct SyncSender::Impl {
  // one worker: the robots it carries, each with the one message that waits for it
  struct Worker {
    std::mutex mutex;
    std::condition_variable wake;
    std::map<std::string, SyncMessage> waiting;
    std::deque<std::string> order;  // robots with a waiting message, oldest first
    std::thread thread;
  };

  ServerUrl server;
  SenderOptions options;
  BridgeLog& log;
  std::function<void(const SyncOutcome&)> on_outcome;
  std::vector<std::unique_ptr<Worker>> workers;
  std::atomic<bool> stop{false};

  // counters
  mutable std::mutex counters_mutex;
  std::condition_variable idle;
  SenderCounters counters;

  // UDP
  int udp_fd = -1;
  sockaddr_storage udp_address{};
  socklen_t udp_length = 0;

  Impl(ServerUrl s, SenderOptions o, BridgeLog& l, std::function<void(const SyncOutcome&)> f)
      : server(std::move(s)), options(std::move(o)), log(l), on_outcome(std::move(f)) {
    if (options.udp) {
      open_udp();
      return;
    }
    const int n = std::max(1, options.workers);
    for (int i = 0; i < n; ++i) workers.push_back(std::make_unique<Worker>());
    for (auto& w : workers) w->thread = std::thread([this, &w = *w] { run(w); });
  }

  ~Impl() {
    stop = true;
    for (auto& w : workers) {
      { const std::lock_guard lock(w->mutex); }
      w->wake.notify_all();
      w->thread.join();
    }
    if (udp_fd >= 0) ::close(udp_fd);
  }

  void open_udp() {
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_DGRAM;
    addrinfo* found = nullptr;
    const std::string port = std::to_string(options.udp->port);
    if (const int rc = ::getaddrinfo(options.udp->host.c_str(), port.c_str(), &hints, &found);
        rc != 0)
      throw Error("--udp " + options.udp->host + ": " + ::gai_strerror(rc));
    udp_fd = ::socket(found->ai_family, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    std::memcpy(&udp_address, found->ai_addr, found->ai_addrlen);
    udp_length = found->ai_addrlen;
    ::freeaddrinfo(found);
    if (udp_fd < 0) throw Error("--udp: cannot open a socket");
  }

  void send_datagram(const SyncMessage& m) {
    nlohmann::json j = to_json(m);
    if (options.token) j["token"] = *options.token;
    const std::string body = j.dump();
    const bool sent = ::sendto(udp_fd, body.data(), body.size(), 0,
                               reinterpret_cast<const sockaddr*>(&udp_address),
                               udp_length) == static_cast<ssize_t>(body.size());
    {
      const std::lock_guard lock(counters_mutex);
      ++(sent ? counters.accepted : counters.failed);
    }
    if (!sent) {
      log.limited("udp",
                  "a datagram for " + m.robot + " could not be sent: " + std::strerror(errno));
      return;
    }
    if (on_outcome) on_outcome({m.robot, m.seq, m.stamp, 0, true, "sent"});
  }

  void queue(SyncMessage m) {
    {
      const std::lock_guard lock(counters_mutex);
      ++counters.queued;
    }
    if (options.udp) {
      send_datagram(m);
      return;
    }
    Worker& w = *workers[std::hash<std::string>{}(m.robot) % workers.size()];
    bool replaced = false;
    {
      const std::lock_guard lock(w.mutex);
      auto [it, inserted] = w.waiting.try_emplace(m.robot);
      replaced = !inserted;
      if (inserted) w.order.push_back(m.robot);
      it->second = std::move(m);
    }
    {
      const std::lock_guard lock(counters_mutex);
      ++(replaced ? counters.superseded : counters.pending);
    }
    w.wake.notify_one();
  }

  // a worker: takes the oldest waiting robot's message, posts it; tries again after a backoff
  // when no server answered
  void run(Worker& w) {
    httplib::Client client(server.host, server.port);
    const auto timeout = std::chrono::duration<double>(options.timeout);
    client.set_connection_timeout(std::chrono::duration_cast<std::chrono::microseconds>(timeout));
    client.set_read_timeout(std::chrono::duration_cast<std::chrono::microseconds>(timeout));
    client.set_write_timeout(std::chrono::duration_cast<std::chrono::microseconds>(timeout));
    client.set_keep_alive(true);
    httplib::Headers headers;
    if (options.token) headers.emplace("Authorization", "Bearer " + *options.token);
    double backoff = options.backoff_min;

    for (;;) {
      // the next message
      SyncMessage m;
      {
        std::unique_lock lock(w.mutex);
        w.wake.wait(lock, [&] { return stop || !w.order.empty(); });
        if (stop) return;
        const std::string robot = std::move(w.order.front());
        w.order.pop_front();
        auto it = w.waiting.find(robot);
        m = std::move(it->second);
        w.waiting.erase(it);
      }

      // post it
      const std::string path = server.prefix + "/api/v1/robots/" + m.robot + "/sync";
      const auto reply = client.Post(path, headers, to_json(m).dump(), "application/json");
      if (!reply || reply->status >= 500) {
        const std::string why = reply ? "HTTP " + std::to_string(reply->status)
                                      : "no answer: " + httplib::to_string(reply.error());
        give_back(w, std::move(m), why);
        // wait before the next try, unless stopped
        std::unique_lock lock(w.mutex);
        w.wake.wait_for(lock, std::chrono::duration<double>(backoff), [&] { return stop.load(); });
        backoff = std::min(options.backoff_max, backoff * 2.0);
        continue;
      }
      backoff = options.backoff_min;
      answered(m, reply->status, reply->body);
    }
  }

  // a message no server answered: it waits again, unless a newer one of its robot came meanwhile
  void give_back(Worker& w, SyncMessage m, const std::string& why) {
    bool superseded = false;
    {
      const std::lock_guard lock(w.mutex);
      auto [it, inserted] = w.waiting.try_emplace(m.robot);
      superseded = !inserted;
      if (inserted) {
        w.order.push_front(m.robot);
        it->second = std::move(m);
      }
    }
    std::uint64_t failed = 0;
    bool was_reachable = false;
    {
      const std::lock_guard lock(counters_mutex);
      failed = ++counters.failed;
      was_reachable = counters.server_reachable;
      counters.server_reachable = false;
      if (superseded) {
        ++counters.superseded;
        --counters.pending;
      }
    }
    idle.notify_all();
    if (was_reachable)
      log.line("server " + server.host + ":" + std::to_string(server.port) + " unreachable (" +
               why + "); each robot's newest sync waits and is retried with backoff");
    else
      log.limited("unreachable", "server still unreachable (" + why + "), " +
                                     std::to_string(failed) + " tries failed so far");
  }

  void answered(const SyncMessage& m, int status, const std::string& body) {
    SyncOutcome o{m.robot, m.seq, m.stamp, status, false, ""};
    nlohmann::json j = nlohmann::json::parse(body, nullptr, false);
    if (status == 200 && j.is_object()) {
      o.accepted = j.value("accepted", false);
      o.reason = j.value("reason", std::string(o.accepted ? "accepted" : "dropped"));
    } else {
      o.reason = j.is_object() && j.contains("error") && j["error"].is_string()
                     ? j["error"].get<std::string>()
                     : "HTTP " + std::to_string(status);
    }
    if (on_outcome) on_outcome(o);
    bool came_back = false;
    std::uint64_t failed = 0;
    {
      const std::lock_guard lock(counters_mutex);
      came_back = !counters.server_reachable;
      counters.server_reachable = true;
      failed = counters.failed;
      --counters.pending;
      ++(status != 200 ? counters.rejected : o.accepted ? counters.accepted : counters.dropped);
    }
    idle.notify_all();
    if (came_back)
      log.line("server reachable again (" + std::to_string(failed) + " tries failed in all)");
    if (status != 200)
      log.limited("refused " + std::to_string(status), "the server refused a sync of " + m.robot +
                                                           " (HTTP " + std::to_string(status) +
                                                           "): " + o.reason.substr(0, 200));
  }
};

SyncSender::SyncSender(ServerUrl server, SenderOptions options, BridgeLog& log,
                       std::function<void(const SyncOutcome&)> on_outcome)
    : impl_(std::make_unique<Impl>(std::move(server), std::move(options), log,
                                   std::move(on_outcome))) {}

SyncSender::~SyncSender() = default;

void SyncSender::send(SyncMessage m) {
  impl_->queue(std::move(m));
}

SenderCounters SyncSender::counters() const {
  const std::lock_guard lock(impl_->counters_mutex);
  return impl_->counters;
}

bool SyncSender::flush(double timeout_s) {
  std::unique_lock lock(impl_->counters_mutex);
  return impl_->idle.wait_for(lock, std::chrono::duration<double>(timeout_s),
                              [&] { return impl_->counters.pending == 0; });
}

}  // namespace pss::bridge
