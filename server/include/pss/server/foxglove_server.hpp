// PSS's predictions for Foxglove and Lichtblick: a WebSocket server speaking the Foxglove
// WebSocket protocol (DESIGN.md, "Foxglove"; subprotocol foxglove.websocket.v1, json messages,
// jsonschema schemas; the bytes in foxglove_protocol.hpp, the messages in foxglove_messages.hpp),
// on Boost.Beast. It works with the Service's public API only, as the HTTP routes do.
//
// Channels: /map (foxglove.Grid, once per subscription), /tf (foxglove.FrameTransforms: map ->
// ROBOT/base_link predicted by PSS, map -> ROBOT/extrapolated), and per robot /pss/ROBOT/pose
// (foxglove.PoseInFrame), /pss/ROBOT/scene (foxglove.SceneUpdate) and /pss/ROBOT/sync (the newest
// sync, once per subscription and again with every new one). A robot's channels are advertised
// when it first syncs and removed when it is evicted (Service::set_robot_listener). Capability
// `time`: every tick sends the server's robot clock.
//
// How it runs:
//  1. One I/O thread owns every connection, channel and subscription (no locks on them). A
//     connection's first request must be a WebSocket upgrade offering the subprotocol: anything
//     else is answered 426 (400 without the subprotocol, or for a request that is not HTTP) with
//     a JSON error, and closed. Beyond max_clients the handshake completes and the connection is
//     closed at once with 1013 and the reason.
//  2. A ticker wakes at `rate` Hz on a grid of the steady clock and hands each robot that someone
//     watches to one of the prediction threads, unless that robot's previous tick is still
//     predicting (then the tick is skipped for it and counted). A prediction thread asks the
//     Service for the robot at now (PSS, the extrapolation when /tf is watched, the spread when
//     the scene is) and makes each message once for every client.
//  3. The messages go to the I/O thread, which queues them on each subscribed client. A client's
//     queue holds at most one message per subscription and robot: a newer one replaces one not
//     yet sent (counted as skipped), so a slow reader gets fewer, fresh messages and its memory
//     is bounded. A client whose write has not finished within stall_timeout (it stopped
//     reading), or whose queue exceeds max_queued_bytes, is dropped; nothing ever waits for a
//     client, and no predictor lock is held while sending.
//  4. Bad input: a text frame that is not a JSON object with an "op" closes that client (1007), a
//     frame over max_message_bytes too (1009); an unknown op, an unsupported one, a subscribe to
//     a channel that does not exist or a subscription id in use get an error status message.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace pss {

class Service;
class Metrics;

struct FoxgloveOptions {
  double rate = 10.0;                          // Hz (at most 30)
  std::size_t max_clients = 32;                // connected at once; the next one is refused
  double stall_timeout = 5.0;                  // s a write may take before its client is dropped
  double handshake_timeout = 10.0;             // s for the HTTP upgrade and the close handshake
  std::size_t max_queued_bytes = 16u << 20;    // per client, beyond: dropped
  std::size_t max_message_bytes = 256u << 10;  // a client's frame at most (beyond: 1009)
  int socket_send_buffer = 256 << 10;          // bytes the kernel holds for a client (SO_SNDBUF)
  int prediction_threads = 2;
  std::string name = "pss";  // serverInfo's name
};

struct FoxgloveCounters {
  std::uint64_t connected = 0;  // clients accepted
  std::uint64_t refused = 0;    // beyond max_clients
  std::uint64_t rejected = 0;   // requests that were no Foxglove WebSocket upgrade (400/426)
  std::uint64_t dropped_stalled = 0, dropped_queue = 0;  // dropped: a write stalled, queue full
  std::uint64_t closed_malformed = 0;  // closed for a malformed or too large frame
  std::uint64_t messages = 0;          // message data frames sent
  std::uint64_t skipped = 0;           // replaced by a newer one before they were sent
  std::uint64_t bytes = 0;             // bytes of the frames sent
  std::uint64_t ticks = 0;             // robot ticks predicted
  std::uint64_t ticks_skipped = 0;     // robot ticks skipped (the previous one still predicting)
  std::uint64_t errors = 0;            // status errors sent to clients
};

class FoxgloveServer {
 public:
  // `service` and `metrics` must outlive the server. Throws pss::Error for a rate outside
  // (0, 30] or no client allowed.
  FoxgloveServer(Service& service, Metrics& metrics, FoxgloveOptions options = {});
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  // Binds host:port (port 0: any free port) and returns the port; throws pss::Error.
  int bind(const std::string& host, int port);
  // Serves on background threads until stop(): follows the service's robots from now on.
  void start();
  void stop();

  std::size_t clients() const;
  std::size_t channels() const;
  FoxgloveCounters counters() const;
  const FoxgloveOptions& options() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pss
