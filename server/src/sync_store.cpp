// The robots' sync logs (see sync_store.hpp).
#include "pss/server/sync_store.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <set>
#include <utility>

#include "pss/server/service_error.hpp"

namespace pss {

namespace {

constexpr std::size_t kChunk = 64 * 1024;           // bytes read at a time
constexpr std::size_t kMaxLine = 1024 * 1024;       // a longer "line" is no message of ours
constexpr std::uint64_t kBisectWindow = 64 * 1024;  // below this, a linear scan is cheaper

// an open log file, closed when it goes
struct File {
  int fd = -1;
  std::uint64_t size = 0;
  explicit File(const std::filesystem::path& path) {
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    struct stat st {};
    if (fd >= 0 && ::fstat(fd, &st) == 0) size = static_cast<std::uint64_t>(st.st_size);
  }
  ~File() {
    if (fd >= 0) ::close(fd);
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  int release() { return std::exchange(fd, -1); }
};

bool pread_all(int fd, char* out, std::size_t length, std::uint64_t offset) {
  while (length > 0) {
    const ssize_t n = ::pread(fd, out, length, static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    out += n;
    length -= static_cast<std::size_t>(n);
    offset += static_cast<std::uint64_t>(n);
  }
  return true;
}

// Lines of a file read forward from an offset through a buffer; `offset` of each line is where
// it starts. Only lines ending with a newline count: a last line without one was being written
// (or torn). A line longer than kMaxLine comes back cut (and so does not parse).
class LineReader {
 public:
  LineReader(const File& f, std::uint64_t offset) : file_(f), next_(offset) {}
  bool next(std::string& line, std::uint64_t& offset) {
    line.clear();
    offset = next_;
    while (next_ < file_.size) {
      if (pos_ == buffer_.size() && !fill()) return false;
      const auto begin = buffer_.begin() + static_cast<std::ptrdiff_t>(pos_);
      const auto nl = std::find(begin, buffer_.end(), '\n');
      const std::size_t n = static_cast<std::size_t>(nl - begin);
      if (line.size() < kMaxLine) line.append(&*begin, std::min(n, kMaxLine - line.size()));
      const std::size_t taken = n + (nl != buffer_.end() ? 1 : 0);
      pos_ += taken;
      next_ += taken;
      if (nl != buffer_.end()) return true;
    }
    return false;
  }
  // where the line returned last ends (after its newline)
  std::uint64_t end() const { return next_; }

 private:
  bool fill() {
    const std::size_t n =
        static_cast<std::size_t>(std::min<std::uint64_t>(kChunk, file_.size - next_));
    buffer_.resize(n);
    pos_ = 0;
    return n > 0 && pread_all(file_.fd, buffer_.data(), n, next_);
  }
  const File& file_;
  std::uint64_t next_;
  std::string buffer_;
  std::size_t pos_ = 0;
};

std::optional<SyncMessage> parse_line(const std::string& line) {
  if (line.find_first_not_of(" \t\r") == std::string::npos) return std::nullopt;
  try {
    return parse_sync(std::string_view(line));
  } catch (const Error&) {
    return std::nullopt;  // torn or foreign: skipped
  }
}

// the newest valid messages of one file, up to n, newest last; read backwards from its end
std::vector<SyncMessage> file_tail(const File& f, std::size_t n) {
  std::vector<SyncMessage> out;
  if (f.fd < 0 || n == 0) return out;
  std::string text;  // the end of the file, from `start`
  std::uint64_t start = f.size;
  std::size_t lines = 0;
  while (start > 0 && lines <= n) {
    const std::uint64_t from = start > kChunk ? start - kChunk : 0;
    std::string chunk(static_cast<std::size_t>(start - from), '\0');
    if (!pread_all(f.fd, chunk.data(), chunk.size(), from)) break;
    lines += static_cast<std::size_t>(std::count(chunk.begin(), chunk.end(), '\n'));
    text.insert(0, chunk);
    start = from;
  }
  // whole lines only (the first is cut unless the text starts the file; a last one without its
  // newline was being written), newest first
  const std::size_t last_newline = text.rfind('\n');
  std::size_t end = last_newline == std::string::npos ? 0 : last_newline + 1;
  while (end > 0 && out.size() < n) {
    const std::size_t nl = end >= 2 ? text.rfind('\n', end - 2) : std::string::npos;
    const std::size_t begin = nl == std::string::npos ? 0 : nl + 1;
    if (begin == 0 && start > 0) break;
    if (auto m = parse_line(text.substr(begin, end - begin))) out.push_back(std::move(*m));
    end = begin;
  }
  std::reverse(out.begin(), out.end());
  return out;
}

// where the first valid line with stamp >= from may start: bisects the file by byte offset
std::uint64_t lower_bound(const File& f, double from) {
  std::uint64_t lo = 0, hi = f.size;  // lines starting before lo all have smaller stamps
  std::string line;
  std::uint64_t at = 0;
  while (hi > lo && hi - lo > kBisectWindow) {
    const std::uint64_t mid = lo + (hi - lo) / 2;
    LineReader r(f, mid);
    r.next(line, at);  // the rest of the line mid falls in
    std::optional<SyncMessage> m;
    while (!m && r.next(line, at)) m = parse_line(line);
    if (!m || m->stamp >= from) {
      hi = mid;
    } else {
      lo = r.end();  // a line start
    }
  }
  return lo;
}

}  // namespace

SyncSlice::SyncSlice(std::string text, std::size_t count, std::optional<double> next_from)
    : text_(std::move(text)), size_(text_.size()), count_(count), next_from_(next_from) {}

SyncSlice::~SyncSlice() {
  for (int fd : fds_) ::close(fd);
}

bool SyncSlice::read(std::uint64_t offset, std::size_t length, std::string& out) const {
  if (offset + length > size_) return false;
  if (runs_.empty()) {
    out.append(text_, static_cast<std::size_t>(offset), length);
    return true;
  }
  // the runs of file bytes that make up the reply, one after the other
  std::uint64_t run_start = 0;
  for (const Run& r : runs_) {
    if (length == 0) break;
    if (offset < run_start + r.length) {
      const std::uint64_t in_run = offset - run_start;
      const std::size_t n =
          static_cast<std::size_t>(std::min<std::uint64_t>(length, r.length - in_run));
      const std::size_t old = out.size();
      out.resize(old + n);
      if (!pread_all(r.fd, out.data() + old, n, r.offset + in_run)) return false;
      offset += n;
      length -= n;
    }
    run_start += r.length;
  }
  return length == 0;
}

SyncStore::SyncStore(std::filesystem::path dir, std::uint64_t max_bytes)
    : dir_(std::move(dir)), max_bytes_(max_bytes) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw Error("--data-dir: cannot create '" + dir_.string() + "': " + ec.message());
}

void SyncStore::append(const std::string& id, std::string_view line) const {
  const auto path = current(id);
  const auto fail = [&](const char* what) {
    throw ServiceError(503, path.string() + ": " + what + ": " + std::strerror(errno));
  };
  int fd = ::open(path.c_str(), O_RDWR | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot open the sync log");
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    fail("cannot read the sync log's size");
  }
  auto size = static_cast<std::uint64_t>(st.st_size);

  // rotate: the current segment becomes the previous one (replacing it)
  if (size > 0 && size + line.size() + 1 > max_bytes_ / 2) {
    ::close(fd);
    if (::rename(path.c_str(), previous(id).c_str()) != 0) fail("cannot rotate the sync log");
    fd = ::open(path.c_str(), O_RDWR | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) fail("cannot open the sync log");
    size = 0;
  }

  // one write of the whole line; after a torn last line (a power cut) on a line of its own
  std::string text;
  text.reserve(line.size() + 2);
  char last = '\n';
  if (size > 0 && ::pread(fd, &last, 1, static_cast<off_t>(size - 1)) != 1) last = '\n';
  if (last != '\n') text += '\n';
  text.append(line);
  text += '\n';
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      fail("cannot append the sync");
    }
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
}

std::vector<std::string> SyncStore::robots() const {
  std::set<std::string> ids;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir_, ec)) {
    std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || !name.ends_with(".jsonl")) continue;
    name.resize(name.size() - 6);
    if (name.ends_with(".1")) name.resize(name.size() - 2);
    if (valid_robot_id(name)) ids.insert(name);
  }
  return {ids.begin(), ids.end()};
}

std::vector<SyncMessage> SyncStore::tail(const std::string& id, std::size_t n,
                                         double max_stamp) const {
  // the current segment, then the previous one while more are needed; drop what is not newer
  // than what comes before it, and stamps beyond max_stamp
  const auto usable = [&](std::vector<SyncMessage> ms) {
    std::vector<SyncMessage> out;
    for (auto& m : ms) {
      if (m.stamp > max_stamp || (!out.empty() && m.stamp <= out.back().stamp)) continue;
      out.push_back(std::move(m));
    }
    return out;
  };
  const File cur(current(id));
  std::vector<SyncMessage> newest = usable(file_tail(cur, n));
  if (newest.size() < n) {
    const File prev(previous(id));
    std::vector<SyncMessage> older = usable(file_tail(prev, n - newest.size()));
    std::erase_if(older, [&](const SyncMessage& m) {
      return !newest.empty() && m.stamp >= newest.front().stamp;
    });
    older.insert(older.end(), std::make_move_iterator(newest.begin()),
                 std::make_move_iterator(newest.end()));
    newest = std::move(older);
  }
  if (newest.size() > n)
    newest.erase(newest.begin(), newest.end() - static_cast<std::ptrdiff_t>(n));
  return newest;
}

std::unique_ptr<SyncSlice> SyncStore::slice(const std::string& id, std::optional<double> from,
                                            std::optional<double> to, std::size_t limit) const {
  std::unique_ptr<SyncSlice> slice(new SyncSlice());
  std::optional<double> last;  // the stamp of the last message taken or passed
  bool done = false;
  for (const auto& path : {previous(id), current(id)}) {
    File f(path);
    if (f.fd < 0 || done) continue;
    // from the first line that may be in range, the lines in range up to the limit (and one
    // more, to tell where to continue)
    LineReader r(f, from ? lower_bound(f, *from) : 0);
    std::string line;
    std::uint64_t at = 0;
    bool used = false;
    while (!done && r.next(line, at)) {
      const auto m = parse_line(line);
      if (!m || (last && m->stamp <= *last) || (from && m->stamp < *from)) continue;
      if (to && m->stamp > *to) {
        done = true;
        break;
      }
      if (slice->count_ == limit) {
        slice->next_from_ = m->stamp;
        done = true;
        break;
      }
      last = m->stamp;
      ++slice->count_;
      // the line with its newline, joined to the run before it when they touch
      const std::uint64_t length = r.end() - at;
      auto& runs = slice->runs_;
      if (!runs.empty() && runs.back().fd == f.fd && runs.back().offset + runs.back().length == at)
        runs.back().length += length;
      else
        runs.push_back({f.fd, at, length});
      slice->size_ += length;
      used = true;
    }
    if (used) slice->fds_.push_back(f.release());
  }
  return slice;
}

void SyncStore::flush() const {
  const int fd = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::syncfs(fd);
  ::close(fd);
}

}  // namespace pss
