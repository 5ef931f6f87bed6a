// The robots' sync logs in a data directory: DIR/ID.jsonl, the current segment, and DIR/ID.1.jsonl,
// the one before. Every accepted sync is appended as one write(2) of its whole line to a file
// opened (O_APPEND) for that write only, so the line is in the kernel before the reply and the
// open descriptors do not grow with the robots. A log is bounded: when the current segment would
// pass half of max_bytes it is renamed over the previous segment first, so a robot's log stays
// within max_bytes (plus one line) and always holds its newest syncs. A rename is atomic, so a
// crash at any moment leaves every line that was written in one of the two segments.
//
// Lines in a log are in the order they were accepted, so their stamps increase; a line that does
// not parse (torn by a power cut) is skipped by every reader.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pss/predictor/sync_message.hpp"

namespace pss {

// Part of a robot's log, as GET .../syncs answers it: the lines of the messages with
// from <= stamp <= to, at most `limit` of them, read from the files as they are streamed (the
// files stay open while the slice lives; a rotation meanwhile does not change what it reads).
// Also made from messages in memory (a service without a data directory).
class SyncSlice {
 public:
  explicit SyncSlice(std::string text, std::size_t count, std::optional<double> next_from);
  ~SyncSlice();
  SyncSlice(const SyncSlice&) = delete;
  SyncSlice& operator=(const SyncSlice&) = delete;

  std::uint64_t size() const { return size_; }  // bytes of JSONL
  std::size_t count() const { return count_; }  // messages
  // the stamp of the first message left out by the limit
  const std::optional<double>& next_from() const { return next_from_; }
  // appends the bytes [offset, offset + length) of the JSONL to `out`; false on a read error
  bool read(std::uint64_t offset, std::size_t length, std::string& out) const;

 private:
  friend class SyncStore;
  struct Run {
    int fd;
    std::uint64_t offset, length;  // in the file
  };
  SyncSlice() = default;
  std::vector<int> fds_;
  std::vector<Run> runs_;
  std::string text_;
  std::uint64_t size_ = 0;
  std::size_t count_ = 0;
  std::optional<double> next_from_;
};

class SyncStore {
 public:
  // `dir` is created when missing; throws pss::Error when it cannot be.
  SyncStore(std::filesystem::path dir, std::uint64_t max_bytes);

  // Appends one message line (without its newline) to the robot's log. Appends for one robot
  // must not run concurrently (the service holds the robot's lock). Throws ServiceError 503
  // when the log cannot be written.
  void append(const std::string& id, std::string_view line) const;

  // the ids that have a log
  std::vector<std::string> robots() const;

  // The newest `n` messages of the robot's log (fewer when it has fewer) with stamps up to
  // max_stamp, oldest first, in increasing stamp order. Reads the files from their ends.
  std::vector<SyncMessage> tail(const std::string& id, std::size_t n,
                                double max_stamp = std::numeric_limits<double>::infinity()) const;

  // The messages with from <= stamp <= to, at most `limit`; finds the first by bisecting the
  // files (their stamps increase) and reads no further than the limit.
  std::unique_ptr<SyncSlice> slice(const std::string& id, std::optional<double> from,
                                   std::optional<double> to, std::size_t limit) const;

  // writes every log through to the disk (syncfs); on a clean stop
  void flush() const;

  std::filesystem::path current(const std::string& id) const { return dir_ / (id + ".jsonl"); }
  std::filesystem::path previous(const std::string& id) const { return dir_ / (id + ".1.jsonl"); }
  std::uint64_t max_bytes() const { return max_bytes_; }

 private:
  std::filesystem::path dir_;
  std::uint64_t max_bytes_;
};

}  // namespace pss
