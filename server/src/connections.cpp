// The HTTP connections: the reading thread and the workers (see connections.hpp).
#include "connections.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <httplib.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <nlohmann/json.hpp>

#include "pss/predictor/types.hpp"
#include "pss/server/http_framer.hpp"
#include "pss/server/metrics.hpp"

namespace pss {

namespace {

using Clock = std::chrono::steady_clock;
constexpr auto kSweepPeriod = std::chrono::milliseconds(100);  // how often deadlines are checked
constexpr auto kDrainTime = std::chrono::seconds(2);  // an answered error waits this for the
                                                      // client to stop sending, then closes

Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

// poll for `events` until the deadline; false when it passed first
bool wait_until(int fd, short events, Clock::time_point deadline) {
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() < 0) return false;
    pollfd p{fd, events, 0};
    const int n = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count() + 1, 60000)));
    if (n > 0) return true;
    if (n < 0 && errno != EINTR) return false;
  }
}

void set_nodelay(int fd) {
  int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
}

void address_of(const sockaddr_storage& a, std::string& ip, int& port) {
  char text[INET6_ADDRSTRLEN] = "";
  if (a.ss_family == AF_INET) {
    const auto& v4 = reinterpret_cast<const sockaddr_in&>(a);
    ::inet_ntop(AF_INET, &v4.sin_addr, text, sizeof text);
    port = ntohs(v4.sin_port);
  } else if (a.ss_family == AF_INET6) {
    const auto& v6 = reinterpret_cast<const sockaddr_in6&>(a);
    ::inet_ntop(AF_INET6, &v6.sin6_addr, text, sizeof text);
    port = ntohs(v6.sin6_port);
  }
  ip = text;
}

const char* reason_of(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 408:
      return "Request Timeout";
    case 411:
      return "Length Required";
    case 413:
      return "Payload Too Large";
    case 431:
      return "Request Header Fields Too Large";
    case 501:
      return "Not Implemented";
    default:
      return "Service Unavailable";
  }
}

// a whole answer with a JSON error, for the answers given before a request reaches a worker
std::string canned(int status, const std::string& message) {
  const std::string body = nlohmann::json{{"error", message}}.dump();
  return "HTTP/1.1 " + std::to_string(status) + " " + reason_of(status) +
         "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
         "\r\nConnection: close\r\n" + (status == 503 ? "Retry-After: 1\r\n" : "") + "\r\n" + body;
}

}  // namespace

struct Connections::Connection {
  int fd = -1;
  std::string remote_ip, local_ip;
  int remote_port = 0, local_port = 0;
  HttpFramer framer;           // received, not yet a request
  std::string request;         // the request a worker answers: head and body
  bool started = false;        // a byte of the current request arrived
  bool in_body = false;        // its header has come
  bool draining = false;       // answered an error: reads what still comes, then closes
  bool peer_gone = false;      // the client closed it, or it broke
  bool counted = false;        // counted in open_ (a draining one no longer is)
  Clock::time_point since;     // when it began waiting for the current request
  Clock::time_point deadline;  // when that wait ends
  std::size_t served = 0;      // requests answered

  explicit Connection(const ConnectionOptions& o)
      : framer(HttpFramer::Limits{o.max_header_bytes, o.max_body_bytes}) {}
};

namespace {

// The bytes of one complete request (as the framer wrote it), for cpp-httplib; answers are
// written with a deadline for each wait.
class ConnectionStream : public httplib::Stream {
 public:
  ConnectionStream(Connections::Connection& c, Clock::duration write_timeout)
      : c_(c), write_timeout_(write_timeout) {}

  bool is_readable() const override { return pos_ < c_.request.size(); }
  bool is_writable() const override {
    return wait_until(c_.fd, POLLOUT, Clock::now() + write_timeout_);
  }
  ssize_t read(char* ptr, size_t size) override {
    const std::size_t n = std::min(size, c_.request.size() - pos_);
    std::memcpy(ptr, c_.request.data() + pos_, n);
    pos_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::send(c_.fd, ptr + done, size - done, MSG_NOSIGNAL);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
      } else if (n < 0 && errno == EINTR) {
        continue;
      } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        if (!wait_until(c_.fd, POLLOUT, Clock::now() + write_timeout_)) return -1;
      } else {
        return -1;
      }
    }
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = c_.remote_ip;
    port = c_.remote_port;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = c_.local_ip;
    port = c_.local_port;
  }
  socket_t socket() const override { return c_.fd; }

 private:
  Connections::Connection& c_;
  Clock::duration write_timeout_;
  std::size_t pos_ = 0;
};

// what the reading thread does with a connection after reading from it
enum class Next { wait, dispatch, close };

}  // namespace

Connections::Connections(ConnectionOptions options, Serve serve, Metrics& metrics)
    : options_(options), serve_(std::move(serve)), metrics_(metrics) {
  if (options_.workers < 1) throw Error("connections: at least one worker");
  if (options_.max_connections < 1) throw Error("--max-connections: expected at least 1");
}

Connections::~Connections() {
  stop();
  for (int fd : {listen_fd_, epoll_fd_, wake_fd_, spare_fd_})
    if (fd >= 0) ::close(fd);
}

int Connections::bind(const std::string& host, int port) {
  const auto fail = [&](const std::string& why) {
    throw Error("--bind/--port: cannot listen on " + host + ":" + std::to_string(port) + ": " +
                why);
  };
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE;
  addrinfo* found = nullptr;
  if (const int e = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found))
    fail(::gai_strerror(e));
  std::string why = "no address";
  for (addrinfo* a = found; a != nullptr && listen_fd_ < 0; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) continue;
    int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) == 0 && ::listen(fd, SOMAXCONN) == 0) {
      listen_fd_ = fd;
    } else {
      why = std::strerror(errno);
      ::close(fd);
    }
  }
  ::freeaddrinfo(found);
  if (listen_fd_ < 0) fail(why);
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  std::string ip;
  int bound = 0;
  address_of(addr, ip, bound);
  return bound;
}

void Connections::start() {
  if (listen_fd_ < 0) throw Error("connections: start() before bind()");
  epoll_fd_ = ::epoll_create1(EPOLL_CLOEXEC);
  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  spare_fd_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (epoll_fd_ < 0 || wake_fd_ < 0)
    throw Error(std::string("connections: ") + std::strerror(errno));
  for (int fd : {listen_fd_, wake_fd_}) {
    epoll_event e{};
    e.events = EPOLLIN;
    e.data.fd = fd;
    ::epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, fd, &e);
  }
  metrics_.set_gauge("pss_http_connections", "Open HTTP connections.",
                     [this] { return static_cast<double>(open()); });
  reader_ = std::thread([this] { read_loop(); });
  for (int i = 0; i < options_.workers; ++i) workers_.emplace_back([this] { work(); });
}

void Connections::stop() {
  if (!reader_.joinable()) return;
  {
    // connections inside a request (a long answer) are cut off
    const std::lock_guard lock(mutex_);
    stopping_ = true;
    for (const int fd : busy_) ::shutdown(fd, SHUT_RDWR);
  }
  wake();
  work_ready_.notify_all();
  reader_.join();
  for (auto& w : workers_) w.join();
  workers_.clear();
  for (auto& c : ready_) close(std::move(c));
  for (auto& c : returned_) close(std::move(c));
  ready_.clear();
  returned_.clear();
  metrics_.set_gauge("pss_http_connections", "", nullptr);
}

void Connections::wake() {
  const std::uint64_t one = 1;
  if (wake_fd_ >= 0 && ::write(wake_fd_, &one, sizeof one) < 0) {
    // the counter is full: the reading thread is awake anyway
  }
}

void Connections::read_loop() {
  std::vector<epoll_event> events(256);
  auto next_sweep = Clock::now() + kSweepPeriod;
  while (!stopping_) {
    const int n = ::epoll_wait(epoll_fd_, events.data(), static_cast<int>(events.size()), 100);
    for (int i = 0; i < n; ++i) {
      const int fd = events[static_cast<std::size_t>(i)].data.fd;
      if (fd == listen_fd_) {
        accept_all();
      } else if (fd == wake_fd_) {
        // answered connections come back for their next request
        std::uint64_t count = 0;
        if (::read(wake_fd_, &count, sizeof count) < 0) {
          // nothing to read: woken for another reason
        }
        park_returned();
      } else if (const auto it = parked_.find(fd); it != parked_.end()) {
        on_readable(*it->second);
        evaluate(it->second);
        if (!it->second) parked_.erase(it);
      }
    }
    if (Clock::now() >= next_sweep) {
      sweep();
      next_sweep = Clock::now() + kSweepPeriod;
    }
  }
  for (auto& [fd, c] : parked_) close(std::move(c));
  parked_.clear();
}

void Connections::park_returned() {
  std::vector<std::unique_ptr<Connection>> back;
  {
    const std::lock_guard lock(mutex_);
    back.swap(returned_);
  }
  for (auto& c : back) park(std::move(c));
}

void Connections::accept_all() {
  for (;;) {
    sockaddr_storage addr{};
    socklen_t len = sizeof addr;
    const int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len,
                             SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno == EINTR || errno == ECONNABORTED) continue;
      if ((errno == EMFILE || errno == ENFILE) && spare_fd_ >= 0) {
        // out of descriptors: the spare one makes room to take the connection and say so
        ::close(spare_fd_);
        const int f = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
        if (f >= 0) {
          const std::string answer = canned(503, "the server is out of file descriptors");
          ::send(f, answer.data(), answer.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
          ::close(f);
        }
        spare_fd_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
        metrics_.add_counter("pss_http_connections_rejected_total",
                             "HTTP connections answered 503 at once (at the limit).");
      }
      return;  // EAGAIN: all taken
    }
    set_nodelay(fd);

    // at the limit: the connection that has waited longest for its request gives way (those
    // answered a moment ago count among the waiting ones)
    if (open_.load() >= options_.max_connections) {
      park_returned();
      auto victim = parked_.end();
      for (auto it = parked_.begin(); it != parked_.end(); ++it)
        if (!it->second->draining &&
            (victim == parked_.end() || it->second->since < victim->second->since))
          victim = it;
      if (victim == parked_.end()) {
        reject(fd, 503, "too many connections (" + std::to_string(options_.max_connections) + ")");
        metrics_.add_counter("pss_http_connections_rejected_total",
                             "HTTP connections answered 503 at once (at the limit).");
        continue;
      }
      close(std::move(victim->second));
      parked_.erase(victim);
      metrics_.add_counter("pss_http_connections_preempted_total",
                           "HTTP connections closed to make room: they had waited longest.");
    }

    auto c = std::make_unique<Connection>(options_);
    c->fd = fd;
    address_of(addr, c->remote_ip, c->remote_port);
    sockaddr_storage local{};
    len = sizeof local;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &len);
    address_of(local, c->local_ip, c->local_port);
    c->since = Clock::now();
    c->deadline = c->since + seconds(options_.header_timeout);
    c->counted = true;
    ++open_;
    metrics_.add_counter("pss_http_connections_total", "HTTP connections accepted.");
    epoll_event e{};
    e.events = EPOLLIN | EPOLLRDHUP;
    e.data.fd = fd;
    ::epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, fd, &e);
    parked_.emplace(fd, std::move(c));
  }
}

void Connections::reject(int fd, int status, const std::string& message) {
  // answer, stop sending, then read (and drop) what the client still sends for a moment, so
  // that it reads the answer rather than a reset
  const std::string answer = canned(status, message);
  ::send(fd, answer.data(), answer.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  ::shutdown(fd, SHUT_WR);
  auto c = std::make_unique<Connection>(options_);
  c->fd = fd;
  c->draining = true;
  c->since = Clock::now();
  c->deadline = c->since + kDrainTime;
  epoll_event e{};
  e.events = EPOLLIN | EPOLLRDHUP;
  e.data.fd = fd;
  if (::epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, fd, &e) == 0 || errno == EEXIST) {
    parked_[fd] = std::move(c);
  } else {
    ::close(fd);
  }
}

void Connections::on_readable(Connection& c) {
  // take what arrived (up to a request's worth); a closed or broken connection goes
  char buffer[16384];
  for (;;) {
    const ssize_t n = ::recv(c.fd, buffer, sizeof buffer, 0);
    if (n > 0) {
      if (c.draining) continue;
      c.framer.feed(std::string_view(buffer, static_cast<std::size_t>(n)));
      if (c.framer.buffered() > c.framer.max_request_bytes()) return;
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
    c.peer_gone = true;  // closed by the client, or broken
    return;
  }
}

void Connections::evaluate(std::unique_ptr<Connection>& c) {
  // gone, draining, or nothing yet
  if (c->peer_gone) {
    close(std::move(c));
    return;
  }
  if (c->draining || c->framer.buffered() == 0) return;
  const auto now = Clock::now();
  if (!c->started) {
    c->started = true;
    if (c->served > 0) c->deadline = now + seconds(options_.header_timeout);
  }
  const int fd = c->fd;

  // the request's bytes so far: refused, not whole yet, or whole
  HttpFramer::Result framed = c->framer.next();
  if (const auto* error = std::get_if<FramingError>(&framed)) {
    ::epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, fd, nullptr);
    c.reset();  // the descriptor lives on in the answer
    --open_;
    reject(fd, error->status, error->message);
    metrics_.add_counter("pss_http_requests_refused_total",
                         "HTTP requests refused before routing (malformed framing, header or "
                         "body too large).");
    return;
  }
  if (const auto* more = std::get_if<HttpFramer::NeedMore>(&framed)) {
    if (!more->header_done) return;
    if (!c->in_body) {
      c->in_body = true;
      c->deadline = now + seconds(options_.body_timeout);
    }
    // acknowledge at once: a client that waits for the acknowledgement of the header before it
    // sends the body (Nagle's algorithm) would wait out the delayed acknowledgement (40 ms)
    int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_QUICKACK, &one, sizeof one);
    if (more->send_continue) {
      static const std::string go_on = "HTTP/1.1 100 Continue\r\n\r\n";
      ::send(fd, go_on.data(), go_on.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    }
    return;
  }
  auto& request = std::get<FramedRequest>(framed);
  c->request = std::move(request.head);
  c->request += request.body;

  // a whole request: to a worker
  ::epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, fd, nullptr);
  {
    const std::lock_guard lock(mutex_);
    ready_.push_back(std::move(c));
  }
  work_ready_.notify_one();
}

void Connections::park(std::unique_ptr<Connection> c) {
  if (stopping_) {
    close(std::move(c));
    return;
  }
  epoll_event e{};
  e.events = EPOLLIN | EPOLLRDHUP;
  e.data.fd = c->fd;
  if (::epoll_ctl(epoll_fd_, EPOLL_CTL_ADD, c->fd, &e) != 0) {
    close(std::move(c));
    return;
  }
  const int fd = c->fd;
  auto& slot = parked_[fd];
  slot = std::move(c);
  evaluate(slot);  // a pipelined request may be there already
  if (!slot) parked_.erase(fd);
}

void Connections::close(std::unique_ptr<Connection> c) {
  if (!c) return;
  ::close(c->fd);
  if (c->counted) --open_;
}

void Connections::sweep() {
  const auto now = Clock::now();
  std::vector<int> expired;
  for (const auto& [fd, c] : parked_)
    if (now >= c->deadline) expired.push_back(fd);
  for (const int fd : expired) {
    auto it = parked_.find(fd);
    auto& c = it->second;
    if (c->draining || (c->served > 0 && !c->started)) {
      close(std::move(c));  // done draining, or idle between requests: closed without a word
    } else {
      ::epoll_ctl(epoll_fd_, EPOLL_CTL_DEL, fd, nullptr);
      c.reset();
      --open_;
      reject(fd, 408, "the request did not arrive in time");
      metrics_.add_counter("pss_http_connections_timed_out_total",
                           "HTTP connections closed because a request did not arrive in time.");
      continue;  // reject() parked it again, draining
    }
    parked_.erase(it);
  }
}

void Connections::work() {
  for (;;) {
    std::unique_ptr<Connection> c;
    {
      std::unique_lock lock(mutex_);
      work_ready_.wait(lock, [&] { return stopping_ || !ready_.empty(); });
      if (stopping_ || ready_.empty()) return;
      c = std::move(ready_.front());
      ready_.pop_front();
      busy_.insert(c->fd);
    }
    // answer one request, then the connection waits for the next in the reading thread
    ConnectionStream stream(*c, seconds(options_.write_timeout));
    const bool last = stopping_ || c->served + 1 >= options_.max_requests;
    bool closed = false, ok = false;
    try {
      ok = serve_(stream, last, closed);
    } catch (...) {
      ok = false;
    }
    {
      const std::lock_guard lock(mutex_);
      busy_.erase(c->fd);
    }
    c->request.clear();
    ++c->served;
    if (!ok || closed || last || stopping_) {
      close(std::move(c));
      continue;
    }
    c->started = false;
    c->in_body = false;
    c->since = Clock::now();
    c->deadline = c->since + seconds(options_.idle_timeout);
    {
      const std::lock_guard lock(mutex_);
      returned_.push_back(std::move(c));
    }
    wake();
  }
}

}  // namespace pss
