// Where one HTTP/1.1 request ends in the bytes of a connection (RFC 9112, sections 2-7): the
// header up to its empty line, then a body of Content-Length bytes or in chunks
// (Transfer-Encoding: chunked, extensions and trailers allowed), within the service's limits.
// Bytes are fed as they arrive, in pieces of any size; each complete request comes out whole, in
// the one form cpp-httplib reads exactly (see http_framer.cpp for why the framing is not
// cpp-httplib's own reader), and a request that cannot be one is an error with the status to
// answer before the connection closes:
//   400  a request line without a method; a header line without a name and ':', folded, with
//        whitespace before ':' or a bare CR, LF or NUL; a Content-Length that is not a number
//        of bytes, or given twice; Content-Length and Transfer-Encoding together, or
//        Transfer-Encoding twice; a chunk size that is not hex, chunk data not followed by CRLF,
//        a trailer line that is no header field
//   411  POST, PUT or PATCH with neither Content-Length nor chunks
//   413  a body (Content-Length, or the chunks' data) over max_body_bytes, or chunk framing
//        (size lines, extensions, trailers) over max_header_bytes
//   431  a header over max_header_bytes
//   501  a Transfer-Encoding other than chunked
// Time is not the framer's: the connection answers 408 when a request is slow to come
// (connections.hpp).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

namespace pss {

// A whole request as cpp-httplib is to read it: `head` is the request line and the header
// fields to the empty line, with a chunked body's Transfer-Encoding replaced by the
// Content-Length of its data and "Expect: 100-continue" taken out (answered when the framer
// said so: NeedMore::send_continue);
// `body` is the body's data (chunks joined, trailers dropped).
struct FramedRequest {
  std::string head;
  std::string body;
};

// A request that cannot be framed: the status to answer and why, for the JSON error.
struct FramingError {
  int status;
  std::string message;
};

class HttpFramer {
 public:
  struct Limits {
    std::size_t max_header_bytes = 16 * 1024;
    std::size_t max_body_bytes = 64 * 1024;
  };

  // no whole request yet
  struct NeedMore {
    bool header_done = false;    // the header has come: what is missing is body
    bool send_continue = false;  // answer "100 Continue" now: the client waits for it before it
                                 // sends the body (true once per request)
  };
  using Result = std::variant<NeedMore, FramedRequest, FramingError>;

  explicit HttpFramer(Limits limits);

  // appends bytes as they came from the client
  void feed(std::string_view bytes);
  // the next request of what was fed: complete (taken out: the bytes after it stay for the
  // next), not yet, or an error (which every later call returns too: the connection must close)
  Result next();

  // bytes fed and not yet taken out as a request
  std::size_t buffered() const { return in_.size(); }
  // the most bytes one request can hold on the wire: after next() says NeedMore, buffered() is
  // never more (so a connection can stop reading there)
  std::size_t max_request_bytes() const;

 private:
  enum class Phase { header, length_body, chunk_size, chunk_data, chunk_end, trailers, done };

  Result fail(int status, std::string message);
  std::optional<FramingError> read_header();
  std::optional<FramingError> read_field(std::string_view line);
  std::optional<FramingError> read_chunks();
  std::size_t line_end();  // where the CRLF of the line at pos_ starts, or npos
  FramedRequest take();

  Limits limits_;
  std::string in_;  // fed, not taken out
  Phase phase_ = Phase::header;
  std::size_t pos_ = 0;                // where parsing goes on in in_
  std::size_t scanned_ = 0;            // in_ up to here holds no CRLF of the line at pos_
  std::size_t header_end_ = 0;         // where the body starts
  std::optional<std::size_t> length_;  // Content-Length
  bool chunked_ = false;
  bool expect_continue_ = false, continue_said_ = false;
  std::size_t chunk_left_ = 0;  // data bytes still to come of this chunk
  std::size_t framing_ = 0;     // bytes of chunk framing so far (not data)
  std::string head_;            // the head being written for cpp-httplib
  std::string body_;            // the chunks' data so far
  std::optional<FramingError> error_;
};

}  // namespace pss
