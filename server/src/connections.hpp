// The HTTP connections of the service: one thread accepts connections and reads requests for all
// of them (epoll), a pool of workers answers complete requests. A connection holds a worker only
// while one of its requests is answered, never while the client is slow to send it or idle
// between requests, so slow or idle clients cannot hold the server:
//   - a request's header must arrive within header_timeout of its first byte (of the connection's
//     start, for the first request), its body within body_timeout after the header; a keep-alive
//     connection may wait idle_timeout for its next request; then it is closed (408);
//   - at most max_connections are open; a new one beyond that takes the place of the one that
//     has waited longest for its request (it is closed), and when every connection is inside a
//     request it is answered 503 and closed;
//   - where a request ends, and whether it can be one, is the HttpFramer's to say
//     (pss/server/http_framer.hpp): a malformed one answers 400, 411 or 501, a header over
//     max_header_bytes 431, a body over max_body_bytes 413, and the connection closes.
// A complete request is handed to `serve` (cpp-httplib's request processing, see
// http_server.cpp) with a Stream over the framed request's bytes; its answer is written with
// write_timeout for each wait on the client.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "pss/server/connection_options.hpp"

namespace httplib {
class Stream;
}

namespace pss {

class Metrics;

class Connections {
 public:
  // Answers one request read from the stream; `close_connection`: say the connection closes;
  // sets `connection_closed` when the client asked for that. False: the connection must close.
  using Serve =
      std::function<bool(httplib::Stream&, bool close_connection, bool& connection_closed)>;

  Connections(ConnectionOptions options, Serve serve, Metrics& metrics);
  ~Connections();
  Connections(const Connections&) = delete;
  Connections& operator=(const Connections&) = delete;

  // Listens on host:port (port 0: any free port) and returns the port; throws pss::Error.
  int bind(const std::string& host, int port);
  // Starts the reading thread and the workers; stop() closes every connection and joins them.
  void start();
  void stop();

  std::size_t open() const { return open_.load(); }
  int listening() const { return listen_fd_; }
  const ConnectionOptions& options() const { return options_; }

  struct Connection;

 private:
  void read_loop();
  void work();
  void accept_all();
  void on_readable(Connection& c);
  void evaluate(std::unique_ptr<Connection>& c);  // dispatches a complete request
  void park(std::unique_ptr<Connection> c);       // back into the reading thread's care
  void park_returned();                           // parks those the workers have answered
  void close(std::unique_ptr<Connection> c);
  void reject(int fd, int status, const std::string& message);  // answers, then closes
  void sweep();                                                 // closes those past their deadline
  void wake();

  ConnectionOptions options_;
  Serve serve_;
  Metrics& metrics_;
  int listen_fd_ = -1, epoll_fd_ = -1, wake_fd_ = -1, spare_fd_ = -1;
  std::atomic<bool> stopping_{false};
  std::atomic<std::size_t> open_{0};
  // the reading thread's own: connections waiting for a request
  std::unordered_map<int, std::unique_ptr<Connection>> parked_;
  // handed between the threads
  std::mutex mutex_;
  std::condition_variable work_ready_;
  std::deque<std::unique_ptr<Connection>> ready_;      // complete requests for the workers
  std::vector<std::unique_ptr<Connection>> returned_;  // answered, back to the reading thread
  std::unordered_set<int> busy_;                       // inside a request, in a worker
  std::thread reader_;
  std::vector<std::thread> workers_;
};

}  // namespace pss
