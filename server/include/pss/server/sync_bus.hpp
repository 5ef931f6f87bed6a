// The syncs of many replicas in one NATS JetStream stream (DESIGN.md, "Many machines"). Every
// accepted sync is published to the stream PSS_SYNCS under the subject pss.sync.<robot> and
// acknowledged by JetStream before the reply; every replica consumes the stream (the newest
// message of each robot, then every new one), so any replica answers for any robot, and reads
// a robot's older messages back from the stream when it needs them (a predictor's learning
// window, GET .../syncs): with a bus the stream is the store, as the data directory is without.
//
// Order: a robot's messages in the stream have increasing stamps, each newer than the one before
// it. A publish names the stream sequence of the robot's newest message as the publisher knows
// it (JetStream's Nats-Expected-Last-Subject-Sequence); JetStream refuses it when another replica
// stored one meanwhile, and the publisher takes that one and compares again. So every replica
// applies the same messages in the same order, and two replicas asked the same state?t= of a
// robot answer the same numbers.
//
// The Service sees only this interface; connect_nats() makes the one that talks to JetStream
// (sync_bus.cpp, the only source that includes nats.h).
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pss/predictor/sync_message.hpp"
#include "pss/server/sync_store.hpp"

namespace pss {

// a message as the stream holds it: the sync and its stream sequence (1, 2, ...)
struct StoredSync {
  SyncMessage message;
  std::uint64_t seq = 0;
};

// what became of a publish
struct Published {
  bool stored = false;  // false: the robot's newest in the stream was not the one expected
  StoredSync newest;    // stored: the message published; else the stream's newest of the robot
};

class SyncBus {
 public:
  using Deliver = std::function<void(const StoredSync&)>;
  virtual ~SyncBus() = default;

  // Call order: start() once, then any of the others from any thread, then stop().
  // start() delivers, from a thread of the bus and one at a time, the newest message of each
  // robot and then every new one in stream order (also those this replica published), until
  // stop(). It returns once the newest message of every robot at the time has been delivered;
  // throws pss::Error when that does not happen within a minute.
  virtual void start(Deliver deliver) = 0;
  // no delivery runs or follows once it returns
  virtual void stop() = 0;

  // Stores `line` (the message as JSON) as the robot's newest when the stream's newest of the
  // robot has sequence `expected` (0: the robot has none). Throws ServiceError 503 when
  // JetStream does not acknowledge it in time (unreachable, no quorum).
  virtual Published publish(const std::string& robot, const std::string& line,
                            std::uint64_t expected) = 0;

  // The robot's newest `n` messages with stamps up to max_stamp, oldest first, and those with
  // from <= stamp <= to, at most `limit` (GET .../syncs), read from the stream. Throw
  // ServiceError 503 when JetStream cannot be read.
  virtual std::vector<SyncMessage> tail(
      const std::string& robot, std::size_t n,
      double max_stamp = std::numeric_limits<double>::infinity()) const = 0;
  virtual std::unique_ptr<SyncSlice> slice(const std::string& robot, std::optional<double> from,
                                           std::optional<double> to, std::size_t limit) const = 0;
};

struct NatsOptions {
  std::vector<std::string> servers;     // nats://HOST:PORT, any of the cluster's
  std::int64_t keep_per_robot = 10000;  // messages per robot the stream keeps (when created)
  int stream_replicas = 1;              // copies of the stream in a JetStream cluster (created)
  double timeout = 2.0;                 // s: for an acknowledgement or a read
};

// The servers of a --nats value: "nats://HOST:PORT[,nats://HOST:PORT..]" (the scheme may be
// left out). Throws pss::Error naming the one that is not such a URL.
std::vector<std::string> parse_nats_servers(const std::string& text);

// Connects to JetStream and creates the stream PSS_SYNCS when it is missing (subjects
// pss.sync.*, at most keep_per_robot messages per robot, file storage). Throws pss::Error with
// one line when the servers cannot be reached, JetStream is not enabled or the stream cannot be
// made. Reconnects by itself afterwards, as long as it lives.
std::unique_ptr<SyncBus> connect_nats(const NatsOptions& options);

}  // namespace pss
