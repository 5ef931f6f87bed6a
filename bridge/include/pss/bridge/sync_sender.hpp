// Delivers a bridge's sync messages to a PSS server: `POST /api/v1/robots/{id}/sync` with the
// sync token as `Authorization: Bearer`, or one UDP datagram each (paper 3.5: fast, unreliable)
// with `robot` and `token` fields. Sending never blocks the caller: each robot's messages go, in
// order, through one of a few workers (a robot is always on the same one), each with its own
// keep-alive connection.
//
// When the server is down or answers 5xx the message waits and is tried again after a backoff
// (doubling from `backoff_min` to `backoff_max`); meanwhile a newer message of the same robot
// replaces it (sync is state-less: only the newest matters), so what waits is at most one message
// a robot. A 4xx answer (a bad token, a stamp too far ahead) is not tried again: it is counted and
// said. A message the server answers as older or duplicate is counted as dropped.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "pss/bridge/bridge_log.hpp"
#include "pss/predictor/sync_message.hpp"

namespace pss::bridge {

// http://HOST[:PORT][/PREFIX] (port 80 when absent); throws pss::Error naming the problem
struct ServerUrl {
  std::string host;
  int port = 80;
  std::string prefix;  // without the trailing slash, "" for none
};
ServerUrl parse_server_url(std::string_view url);

// HOST:PORT of a UDP sync intake; throws pss::Error
struct UdpTarget {
  std::string host;
  int port = 0;
};
UdpTarget parse_udp_target(std::string_view text);

struct SenderOptions {
  std::optional<std::string> token;  // the server's sync token
  std::optional<UdpTarget> udp;      // send datagrams there instead of HTTP requests
  int workers = 4;                   // HTTP connections at once
  double backoff_min = 0.1;          // s
  double backoff_max = 5.0;          // s
  double timeout = 5.0;              // s for connecting and for each reply
};

// What became of one message that reached the server (or left as a datagram).
struct SyncOutcome {
  std::string robot;
  std::optional<std::uint64_t> seq;
  double stamp = 0.0;
  int status = 0;         // HTTP status; 0 for a datagram
  bool accepted = false;  // the server took it as the robot's newest (a datagram: sent)
  std::string reason;     // "accepted", "older", "duplicate", the error of a 4xx
};

struct SenderCounters {
  std::uint64_t queued = 0;      // messages given to send()
  std::uint64_t accepted = 0;    // taken by the server (datagrams: sent)
  std::uint64_t dropped = 0;     // answered as older or duplicate
  std::uint64_t rejected = 0;    // answered 4xx: not tried again
  std::uint64_t failed = 0;      // tries that reached no server or got 5xx (tried again)
  std::uint64_t superseded = 0;  // replaced, while waiting, by a newer one of the same robot
  std::uint64_t pending = 0;     // waiting now
  bool server_reachable = true;  // the last try reached the server
};

class SyncSender {
 public:
  // `on_outcome` (optional) is called from the workers for each answered message
  SyncSender(ServerUrl server, SenderOptions options, BridgeLog& log,
             std::function<void(const SyncOutcome&)> on_outcome = {});
  ~SyncSender();  // stops at once: what still waits is not sent
  SyncSender(const SyncSender&) = delete;
  SyncSender& operator=(const SyncSender&) = delete;

  // queues `m` (whose robot must be a valid id) for its robot's worker
  void send(SyncMessage m);
  SenderCounters counters() const;
  // waits until nothing waits or `timeout_s` passed; whether nothing waits
  bool flush(double timeout_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pss::bridge
