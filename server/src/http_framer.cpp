// The HTTP request framer (see http_framer.hpp).
//
// Why not cpp-httplib's own reader: cpp-httplib (Debian 12's 0.11.4) parses the request and its
// body in Server::process_request, pulling bytes from a blocking Stream. It is what the service
// uses for everything after framing (request line, header fields, URL decoding, routing, the
// answer), but it cannot frame for connections.cpp, whose one reading thread must learn from the
// bytes a client has sent so far whether a request is whole, without a worker waiting on a slow
// client:
//   - it has no way to say "not yet": a Stream that runs out reads as the end of the request
//     (a body cut short is a 400, a POST without Content-Length reads until the client closes),
//     and its reading functions (detail::read_headers, read_content_chunked) are not in the
//     Debian header at all, only in the shared library;
//   - it has no limit on a whole header (only 8 KiB a line, at build time), so no 431;
//   - it is lenient where a framer in front of a proxy must not be: Content-Length by strtoull
//     ("-1", "12abc", "%35" after URL-decoding header values), the first of two Content-Lengths
//     kept, Transfer-Encoding beside Content-Length taken without a word, chunk sizes by strtoul
//     (" 5", "+5", "0x5"), chunk data not followed by CRLF taken, a Transfer-Encoding other than
//     exactly "chunked" ("gzip, chunked") read as a body until the client closes, a header name
//     with a space before ':' kept as another header;
//   - it refuses chunked trailers (400), which RFC 9112 7.1.2 allows.
// So the framer here decides where a request ends and refuses what is malformed, and hands
// cpp-httplib the request in the one form it reads exactly: a head with a Content-Length (the
// chunks joined) and that many bytes of body.
#include "pss/server/http_framer.hpp"

#include <algorithm>
#include <cstddef>

namespace pss {

namespace {

constexpr std::size_t kNone = std::string::npos;

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? char(c - 'A' + 'a') : c; };
           return lower(x) == lower(y);
         });
}

bool space(char c) {
  return c == ' ' || c == '\t';
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

int hex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// a piece of the request for a message: at most 40 bytes, control characters as '?'
std::string quoted(std::string_view s) {
  std::string out(s.substr(0, 40));
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return "'" + out + (s.size() > 40 ? "...'" : "'");
}

// a line of the header must not hold a lone CR or LF (cpp-httplib would split it there) or NUL
bool clean(std::string_view line) {
  return line.find_first_of(std::string_view("\r\n\0", 3)) == kNone;
}

// why `line` is not a header (or trailer) field "name: value", or nothing
std::optional<std::string> field_syntax(std::string_view line) {
  if (!line.empty() && space(line.front()))
    return "a folded header line (obs-fold) " + quoted(line);
  const std::size_t colon = line.find(':');
  if (colon == kNone || colon == 0) return "a header line without a name and ':' " + quoted(line);
  if (std::any_of(line.begin(), line.begin() + static_cast<std::ptrdiff_t>(colon), space))
    return "whitespace before ':' in the header field " + quoted(line.substr(0, colon));
  if (!clean(line)) return "a header line with a bare CR, LF or NUL " + quoted(line);
  return std::nullopt;
}

// the field's name and its value without the whitespace around it
std::pair<std::string_view, std::string_view> name_value(std::string_view line) {
  const std::size_t colon = line.find(':');
  return {line.substr(0, colon), trim(line.substr(colon + 1))};
}

FramingError body_too_large(const HttpFramer::Limits& limits) {
  return FramingError{
      413, "request body larger than " + std::to_string(limits.max_body_bytes / 1024) + " KiB"};
}

}  // namespace

HttpFramer::HttpFramer(Limits limits) : limits_(limits) {}

void HttpFramer::feed(std::string_view bytes) {
  in_.append(bytes);
}

std::size_t HttpFramer::max_request_bytes() const {
  // the header, the body's data and the chunks' framing, each at its limit, and the first byte
  // of the CRLF after a chunk's data, which may wait for its second
  return 2 * limits_.max_header_bytes + limits_.max_body_bytes + 1;
}

HttpFramer::Result HttpFramer::fail(int status, std::string message) {
  error_ = FramingError{status, std::move(message)};
  return *error_;
}

HttpFramer::Result HttpFramer::next() {
  if (error_) return *error_;
  if (phase_ == Phase::header) {
    // empty lines before a request are skipped (RFC 9112 2.2)
    while (in_.size() >= 2 && in_[0] == '\r' && in_[1] == '\n') {
      in_.erase(0, 2);
      scanned_ = 0;
    }
    // the header's end
    const std::size_t end = in_.find("\r\n\r\n", scanned_ >= 3 ? scanned_ - 3 : 0);
    const auto too_large = [&] {
      return fail(
          431, "request header larger than " + std::to_string(limits_.max_header_bytes) + " bytes");
    };
    if (end == kNone) {
      if (in_.size() > limits_.max_header_bytes) return too_large();
      scanned_ = in_.size();
      return NeedMore{};
    }
    header_end_ = end + 4;
    scanned_ = 0;
    if (header_end_ > limits_.max_header_bytes) return too_large();
    if (auto e = read_header()) return fail(e->status, std::move(e->message));
  }
  // the body
  if (phase_ == Phase::length_body) {
    if (in_.size() >= header_end_ + length_.value_or(0)) return take();
  } else if (auto e = read_chunks()) {
    return fail(e->status, std::move(e->message));
  } else if (phase_ == Phase::done) {
    return take();
  }
  NeedMore more;
  more.header_done = true;
  more.send_continue = expect_continue_ && !continue_said_;
  continue_said_ = continue_said_ || more.send_continue;
  return more;
}

std::optional<FramingError> HttpFramer::read_header() {
  // the request line: only its method matters here (cpp-httplib reads the rest)
  std::size_t end = in_.find("\r\n");
  const std::string_view request_line = std::string_view(in_).substr(0, end);
  const std::size_t space_at = request_line.find(' ');
  if (space_at == kNone || space_at == 0 || !clean(request_line))
    return FramingError{400, "a malformed request line " + quoted(request_line)};
  const std::string method(request_line.substr(0, space_at));
  head_.assign(request_line);
  head_ += "\r\n";
  // the fields, each kept for cpp-httplib unless the framer answers for it
  for (std::size_t begin = end + 2; begin < header_end_ - 2; begin = end + 2) {
    end = in_.find("\r\n", begin);
    if (auto e = read_field(std::string_view(in_).substr(begin, end - begin))) return e;
  }
  if (chunked_ && length_)
    return FramingError{400, "Content-Length and Transfer-Encoding together"};
  if (!chunked_ && !length_ && (method == "POST" || method == "PUT" || method == "PATCH"))
    return FramingError{411, method + " without Content-Length (or Transfer-Encoding: chunked)"};
  pos_ = header_end_;
  phase_ = chunked_ ? Phase::chunk_size : Phase::length_body;
  return std::nullopt;
}

std::optional<FramingError> HttpFramer::read_field(std::string_view line) {
  if (auto why = field_syntax(line)) return FramingError{400, *why};
  const auto [name, value] = name_value(line);
  if (iequals(name, "Content-Length")) {
    if (length_) return FramingError{400, "Content-Length given twice"};
    // digits only; past the limit it is too large, however many digits follow
    if (value.empty() || value.find_first_not_of("0123456789") != kNone)
      return FramingError{400, "Content-Length: expected a number of bytes, got " + quoted(value)};
    std::size_t n = 0;
    for (const char c : value)
      n = std::min(n * 10 + static_cast<std::size_t>(c - '0'), limits_.max_body_bytes + 1);
    if (n > limits_.max_body_bytes) return body_too_large(limits_);
    length_ = n;
  } else if (iequals(name, "Transfer-Encoding")) {
    if (chunked_) return FramingError{400, "Transfer-Encoding given twice"};
    if (!iequals(value, "chunked"))
      return FramingError{
          501, "Transfer-Encoding " + quoted(value) + " is not supported (only chunked)"};
    chunked_ = true;
    return std::nullopt;  // replaced by a Content-Length once the chunks are in
  } else if (iequals(name, "Expect") && iequals(value, "100-continue")) {
    expect_continue_ = true;
    return std::nullopt;  // answered here, when the body is still to come
  }
  head_.append(line);
  head_ += "\r\n";
  return std::nullopt;
}

std::size_t HttpFramer::line_end() {
  const std::size_t e = in_.find("\r\n", std::max(pos_, scanned_ >= 1 ? scanned_ - 1 : 0));
  scanned_ = e == kNone ? in_.size() : 0;
  return e;
}

std::optional<FramingError> HttpFramer::read_chunks() {
  // the chunks' framing: what is not data, bounded like a header
  const auto framing_too_large = [&](std::size_t pending) -> std::optional<FramingError> {
    if (framing_ + pending <= limits_.max_header_bytes) return std::nullopt;
    return FramingError{413, "chunk framing (sizes, extensions, trailers) larger than " +
                                 std::to_string(limits_.max_header_bytes) + " bytes"};
  };
  // the next line (a chunk size or a trailer) without its CRLF, nothing while it has not all
  // come; counted against that bound before what it says is read, so that a line too long is a
  // 413 however its bytes arrive
  std::optional<FramingError> error;
  const auto next_line = [&]() -> std::optional<std::string_view> {
    const std::size_t e = line_end();
    if (e == kNone) {
      error = framing_too_large(in_.size() - pos_);
      return std::nullopt;
    }
    framing_ += e + 2 - pos_;
    if ((error = framing_too_large(0))) return std::nullopt;
    const std::string_view line = std::string_view(in_).substr(pos_, e - pos_);
    pos_ = e + 2;
    return line;
  };
  for (;;) {
    switch (phase_) {
      case Phase::chunk_size: {
        // the size in hex, then optional whitespace and extensions after ';' (ignored)
        const auto line = next_line();
        if (!line) return error;
        std::size_t size = 0, digits = 0;
        while (digits < line->size() && hex((*line)[digits]) >= 0)
          size = std::min(size * 16 + static_cast<std::size_t>(hex((*line)[digits++])),
                          limits_.max_body_bytes + 1);
        const std::string_view rest = trim(line->substr(digits));
        if (digits == 0 || (!rest.empty() && rest.front() != ';') || !clean(*line))
          return FramingError{400, "a malformed chunk size line " + quoted(*line)};
        if (size > limits_.max_body_bytes - body_.size()) return body_too_large(limits_);
        chunk_left_ = size;
        phase_ = size == 0 ? Phase::trailers : Phase::chunk_data;
        break;
      }
      case Phase::chunk_data: {
        const std::size_t n = std::min(chunk_left_, in_.size() - pos_);
        body_.append(in_, pos_, n);
        pos_ += n;
        chunk_left_ -= n;
        if (chunk_left_ > 0) return std::nullopt;
        phase_ = Phase::chunk_end;
        break;
      }
      case Phase::chunk_end: {
        // the CRLF after a chunk's data, byte by byte
        const std::string_view end = std::string_view(in_).substr(pos_, 2);
        if (end != std::string_view("\r\n").substr(0, end.size()))
          return FramingError{400, "chunk data not followed by CRLF"};
        if (end.size() < 2) return std::nullopt;
        pos_ += 2;
        framing_ += 2;
        if (auto too_large = framing_too_large(0)) return too_large;
        phase_ = Phase::chunk_size;
        break;
      }
      case Phase::trailers: {
        // fields up to an empty line; dropped (RFC 9112 7.1.2)
        const auto line = next_line();
        if (!line) return error;
        if (line->empty()) {
          phase_ = Phase::done;
          return std::nullopt;
        }
        if (auto why = field_syntax(*line)) return FramingError{400, "in the trailers: " + *why};
        break;
      }
      case Phase::header:
      case Phase::length_body:
      case Phase::done:
        return std::nullopt;
    }
  }
}

FramedRequest HttpFramer::take() {
  FramedRequest r;
  r.head = std::move(head_);
  std::size_t end = header_end_;
  if (chunked_) {
    r.head += "Content-Length: " + std::to_string(body_.size()) + "\r\n";
    r.body = std::move(body_);
    end = pos_;
  } else {
    r.body = in_.substr(header_end_, length_.value_or(0));
    end += r.body.size();
  }
  r.head += "\r\n";
  in_.erase(0, end);
  // ready for the next request
  phase_ = Phase::header;
  pos_ = scanned_ = header_end_ = chunk_left_ = framing_ = 0;
  length_.reset();
  chunked_ = expect_continue_ = continue_said_ = false;
  head_.clear();
  body_.clear();
  return r;
}

}  // namespace pss
