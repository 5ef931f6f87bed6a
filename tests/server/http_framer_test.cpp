// The HTTP request framer: a request comes out the same whatever pieces its bytes arrive in
// (byte by byte, every split in two), pipelined requests in order, chunked bodies with
// extensions and trailers joined for cpp-httplib (which reads what comes out exactly), and every
// malformed or oversize request refused with its status, in every split too.
#include "pss/server/http_framer.hpp"

#include <gtest/gtest.h>
#include <httplib.h>

#include <cstring>
#include <optional>
#include <string>
#include <vector>

namespace pss {
namespace {

// the service's own limits (ConnectionOptions' defaults): 16 KiB of header, 64 KiB of body
const HttpFramer::Limits kLimits{16 * 1024, 64 * 1024};

// what a framer made of a connection's bytes: its requests in order, then its error if any
struct Framed {
  std::vector<FramedRequest> requests;
  std::optional<FramingError> error;
  std::size_t left = 0;  // bytes fed that are not part of a request
};

// feeds `pieces` one after the other, taking out every request after each
Framed frame(const std::vector<std::string>& pieces, HttpFramer::Limits limits = kLimits) {
  HttpFramer framer(limits);
  Framed out;
  for (const auto& piece : pieces) {
    framer.feed(piece);
    for (;;) {
      HttpFramer::Result r = framer.next();
      if (auto* request = std::get_if<FramedRequest>(&r)) {
        out.requests.push_back(std::move(*request));
        continue;
      }
      if (auto* error = std::get_if<FramingError>(&r)) out.error = *error;
      break;
    }
    if (out.error) break;
  }
  out.left = framer.buffered();
  return out;
}

std::vector<std::string> bytes_of(const std::string& text) {
  std::vector<std::string> out;
  for (const char c : text) out.emplace_back(1, c);
  return out;
}

// a readable account of what was framed, for comparisons and failure messages
std::string describe(const Framed& f) {
  std::string s;
  for (const auto& r : f.requests) s += "[" + r.head + "|" + r.body + "]";
  if (f.error) s += "error " + std::to_string(f.error->status) + ": " + f.error->message;
  return s + " (" + std::to_string(f.left) + " left)";
}

// frames `text` whole, byte by byte and split in two at every place: the same every time
Framed frame_every_way(const std::string& text, HttpFramer::Limits limits = kLimits) {
  const Framed whole = frame({text}, limits);
  EXPECT_EQ(describe(frame(bytes_of(text), limits)), describe(whole)) << "byte by byte";
  for (std::size_t i = 0; i <= text.size(); ++i)
    EXPECT_EQ(describe(frame({text.substr(0, i), text.substr(i)}, limits)), describe(whole))
        << "split at " << i;
  return whole;
}

// `text` is refused with `status`, whole and byte by byte, and no request comes out before
void expect_refused(const std::string& text, int status, HttpFramer::Limits limits = kLimits) {
  for (const Framed& f : {frame({text}, limits), frame(bytes_of(text), limits)}) {
    ASSERT_TRUE(f.error) << text.substr(0, 200) << " -> " << describe(f);
    EXPECT_EQ(f.error->status, status) << text.substr(0, 200) << " -> " << f.error->message;
    EXPECT_FALSE(f.error->message.empty());
    EXPECT_TRUE(f.requests.empty()) << describe(f);
  }
}

const std::string kGet = "GET /api/v1/robots HTTP/1.1\r\nHost: pss\r\n\r\n";
const std::string kPost =
    "POST /api/v1/robots/r1/sync HTTP/1.1\r\nHost: pss\r\nContent-Type: application/json\r\n"
    "Content-Length: 8\r\n\r\n{\"a\": 1}";
// the same body in three chunks, with extensions (one after whitespace) and a trailer
const std::string kChunked =
    "POST /api/v1/robots/r1/sync HTTP/1.1\r\nHost: pss\r\nContent-Type: application/json\r\n"
    "Transfer-Encoding: chunked\r\n\r\n"
    "4;name=value\r\n{\"a\"\r\n3\r\n: 1\r\n1 ; last\r\n}\r\n0\r\nX-Checksum: 9\r\n\r\n";
// what cpp-httplib is given for either: one head with Content-Length, the 8 bytes of body
const std::string kPostHead =
    "POST /api/v1/robots/r1/sync HTTP/1.1\r\nHost: pss\r\nContent-Type: application/json\r\n"
    "Content-Length: 8\r\n\r\n";

TEST(HttpFramer, ARequestComesOutTheSameInEverySplitOfItsBytes) {
  const Framed get = frame_every_way(kGet);
  ASSERT_EQ(get.requests.size(), 1u) << describe(get);
  EXPECT_EQ(get.requests[0].head, kGet);
  EXPECT_EQ(get.requests[0].body, "");
  EXPECT_EQ(get.left, 0u);

  const Framed post = frame_every_way(kPost);
  ASSERT_EQ(post.requests.size(), 1u) << describe(post);
  EXPECT_EQ(post.requests[0].head, kPostHead);
  EXPECT_EQ(post.requests[0].body, "{\"a\": 1}");
}

TEST(HttpFramer, ChunksAreJoinedTheirExtensionsIgnoredAndTrailersDropped) {
  const Framed f = frame_every_way(kChunked);
  ASSERT_EQ(f.requests.size(), 1u) << describe(f);
  EXPECT_EQ(f.requests[0].head, kPostHead);  // Transfer-Encoding became Content-Length
  EXPECT_EQ(f.requests[0].body, "{\"a\": 1}");
  EXPECT_EQ(f.left, 0u);
  // no trailers, an empty body, and the token's case
  const Framed empty = frame_every_way(
      "POST /x HTTP/1.1\r\nTransfer-Encoding: Chunked\r\nContent-Type: "
      "text/plain\r\n\r\n0\r\n\r\n");
  ASSERT_EQ(empty.requests.size(), 1u) << describe(empty);
  EXPECT_EQ(empty.requests[0].head,
            "POST /x HTTP/1.1\r\nContent-Type: text/plain\r\nContent-Length: 0\r\n\r\n");
}

TEST(HttpFramer, PipelinedRequestsComeOutInOrder) {
  // empty lines between requests are skipped (RFC 9112 2.2)
  const Framed f = frame_every_way(kPost + kGet + "\r\n" + kChunked + kGet + "GET /hal");
  ASSERT_EQ(f.requests.size(), 4u) << describe(f);
  EXPECT_EQ(f.requests[0].head, kPostHead);
  EXPECT_EQ(f.requests[1].head, kGet);
  EXPECT_EQ(f.requests[2].head, kPostHead);
  EXPECT_EQ(f.requests[2].body, "{\"a\": 1}");
  EXPECT_EQ(f.requests[3].head, kGet);
  EXPECT_FALSE(f.error);
  EXPECT_EQ(f.left, 8u);  // "GET /hal": the start of a fifth, kept for its bytes to come
}

TEST(HttpFramer, ABodyOnAGetIsFramedByItsLength) {
  // cpp-httplib does not read a GET's body: framed here, it cannot be taken for the next request
  const Framed f = frame_every_way("GET /x HTTP/1.1\r\nContent-Length: 3\r\n\r\nabc" + kGet);
  ASSERT_EQ(f.requests.size(), 2u) << describe(f);
  EXPECT_EQ(f.requests[0].body, "abc");
  EXPECT_EQ(f.requests[1].head, kGet);
}

TEST(HttpFramer, ExpectContinueIsAskedForOnceAndNotPassedOn) {
  HttpFramer framer(kLimits);
  framer.feed("POST /x HTTP/1.1\r\nExpect: 100-continue\r\nContent-Length: 2\r\n\r\n");
  auto first = framer.next();
  ASSERT_TRUE(std::holds_alternative<HttpFramer::NeedMore>(first));
  EXPECT_TRUE(std::get<HttpFramer::NeedMore>(first).header_done);
  EXPECT_TRUE(std::get<HttpFramer::NeedMore>(first).send_continue);
  framer.feed("o");
  auto second = framer.next();
  ASSERT_TRUE(std::holds_alternative<HttpFramer::NeedMore>(second));
  EXPECT_FALSE(std::get<HttpFramer::NeedMore>(second).send_continue);  // once
  framer.feed("k");
  auto done = framer.next();
  ASSERT_TRUE(std::holds_alternative<FramedRequest>(done));
  // cpp-httplib would answer a second "100 Continue" for the field
  EXPECT_EQ(std::get<FramedRequest>(done).head, "POST /x HTTP/1.1\r\nContent-Length: 2\r\n\r\n");
  EXPECT_EQ(std::get<FramedRequest>(done).body, "ok");
  // a body that came with its header needs no "100 Continue"
  framer.feed("POST /x HTTP/1.1\r\nExpect: 100-continue\r\nContent-Length: 2\r\n\r\nok");
  EXPECT_TRUE(std::holds_alternative<FramedRequest>(framer.next()));
}

TEST(HttpFramer, RequestsAtTheLimitsAreTaken) {
  // a header of exactly 16 KiB, a body of exactly 64 KiB by length and by chunks
  const std::string start = "POST /x HTTP/1.1\r\nContent-Length: 65536\r\nX-Pad: ";
  const std::string header = start + std::string(16 * 1024 - start.size() - 4, 'p') + "\r\n\r\n";
  ASSERT_EQ(header.size(), 16u * 1024u);
  const Framed by_length = frame({header + std::string(64 * 1024, 'b')});
  ASSERT_EQ(by_length.requests.size(), 1u) << describe(by_length).substr(0, 200);
  EXPECT_EQ(by_length.requests[0].body.size(), 64u * 1024u);
  const Framed by_chunks = frame({"POST /x HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n8000\r\n" +
                                  std::string(0x8000, 'b') + "\r\n8000\r\n" +
                                  std::string(0x8000, 'c') + "\r\n0\r\n\r\n"});
  ASSERT_EQ(by_chunks.requests.size(), 1u) << describe(by_chunks).substr(0, 200);
  EXPECT_EQ(by_chunks.requests[0].body.size(), 64u * 1024u);
}

TEST(HttpFramer, OversizeHeadersAre431) {
  // one byte past the 16 KiB limit: before its end has come, and when it comes whole
  expect_refused("GET /x HTTP/1.1\r\nX-Pad: " + std::string(16 * 1024, 'p'), 431);
  const std::string start = "GET /x HTTP/1.1\r\nX-Pad: ";
  expect_refused(start + std::string(16 * 1024 + 1 - start.size() - 4, 'p') + "\r\n\r\n", 431);
}

TEST(HttpFramer, OversizeBodiesAndChunksAre413) {
  // by its Content-Length, at once (the body is never waited for), however many digits
  expect_refused("POST /x HTTP/1.1\r\nContent-Length: 65537\r\n\r\n", 413);
  expect_refused("POST /x HTTP/1.1\r\nContent-Length: 99999999999999999999999999\r\n\r\n", 413);
  // chunks: the one that would pass 64 KiB is refused at its size line, before its data
  const std::string head = "POST /x HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n";
  expect_refused(head + "8000\r\n" + std::string(0x8000, 'b') + "\r\n8001\r\n", 413);
  expect_refused(head + "ffffffffffffffffffffffffffffffff\r\n", 413);
  // chunk framing counts like a header (16 KiB): an endless extension, endless trailers, or
  // 1-byte chunks, whose framing (5 bytes each: 4000 of them make 20000) passes 16 KiB long
  // before their data would pass 64 KiB
  expect_refused(head + "1;" + std::string(16 * 1024, 'e'), 413);
  // a line too long is 413 before what it says is read: the same whether its end comes with it
  // or after the framer has seen too many of its bytes
  expect_refused(head + "4" + std::string(16 * 1024, '\xff') + "\r\n", 413);
  expect_refused(head + "0\r\nX-T: " + std::string(16 * 1024, 't'), 413);
  std::string tiny = head;
  for (int i = 0; i < 4000; ++i) tiny += "1\r\nb\r\n";
  expect_refused(tiny, 413);
}

TEST(HttpFramer, MalformedChunksAre400) {
  const std::string head = "POST /x HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n";
  // sizes cpp-httplib's strtoul would take (" 5", "+5", "0x5"), or not a size at all
  for (const char* size : {"", "x", "-1", "+5", "0x5", " 5", "5 x", "5x", "5\rx", "5\n"})
    expect_refused(head + size + "\r\nhello\r\n0\r\n\r\n", 400);
  // the data not followed by CRLF (cpp-httplib takes it, and reads the rest as what comes next)
  expect_refused(head + "5\r\nhelloXY0\r\n\r\n", 400);
  expect_refused(head + "5\r\nhello\rX", 400);
  // a trailer that is no header field
  expect_refused(head + "0\r\nno colon\r\n\r\n", 400);
}

TEST(HttpFramer, BadContentLengthsAre400) {
  for (const char* value : {"-1", "abc", "12abc", "%35", "5, 5", "5 5", "+5", ""})
    expect_refused(std::string("POST /x HTTP/1.1\r\nContent-Length: ") + value + "\r\n\r\nhello",
                   400);
  // given twice, the same or not (nginx refuses both too)
  expect_refused("POST /x HTTP/1.1\r\nContent-Length: 5\r\nContent-Length: 5\r\n\r\nhello", 400);
  expect_refused("POST /x HTTP/1.1\r\nContent-Length: 5\r\nContent-Length: 3\r\n\r\nhello", 400);
  // with Transfer-Encoding, in either order (RFC 9112 6.3: a smuggling attempt)
  expect_refused(
      "POST /x HTTP/1.1\r\nContent-Length: 5\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n", 400);
  expect_refused(
      "POST /x HTTP/1.1\r\nTransfer-Encoding: chunked\r\nContent-Length: 5\r\n\r\n0\r\n\r\n", 400);
  // whitespace around the value is no part of it
  const Framed spaced = frame({"POST /x HTTP/1.1\r\nContent-Length: \t5 \r\n\r\nhello"});
  ASSERT_EQ(spaced.requests.size(), 1u) << describe(spaced);
  EXPECT_EQ(spaced.requests[0].body, "hello");
}

TEST(HttpFramer, TransferEncodingsOtherThanChunkedAre501) {
  for (const char* coding : {"gzip", "gzip, chunked", "chunked, gzip", "identity", "chunked;q=1"})
    expect_refused(
        std::string("POST /x HTTP/1.1\r\nTransfer-Encoding: ") + coding + "\r\n\r\n0\r\n\r\n", 501);
  expect_refused(
      "POST /x HTTP/1.1\r\nTransfer-Encoding: chunked\r\nTransfer-Encoding: "
      "chunked\r\n\r\n0\r\n\r\n",
      400);
}

TEST(HttpFramer, BodiesWithoutALengthAre411) {
  for (const char* method : {"POST", "PUT", "PATCH"})
    expect_refused(std::string(method) + " /x HTTP/1.1\r\nHost: pss\r\n\r\n", 411);
  // other methods have no body then
  const Framed f = frame({"DELETE /x HTTP/1.1\r\n\r\n" + kGet});
  EXPECT_EQ(f.requests.size(), 2u) << describe(f);
}

TEST(HttpFramer, MalformedHeaderLinesAre400) {
  for (const char* line : {"Content-Length : 5",  // RFC 9112 5.1: whitespace before ':'
                           " folded",             // obs-fold, RFC 9112 5.2
                           "no colon", ": no name", "X-A: a\nContent-Length: 5", "X-A: a\rb"})
    expect_refused(
        std::string("POST /x HTTP/1.1\r\nContent-Length: 5\r\n") + line + "\r\n\r\nhello", 400);
  expect_refused("GARBAGE\r\n\r\n", 400);  // no request line
}

TEST(HttpFramer, AnErrorStaysAndNothingMoreComesOut) {
  HttpFramer framer(kLimits);
  framer.feed("POST /x HTTP/1.1\r\nContent-Length: -1\r\n\r\n");
  ASSERT_TRUE(std::holds_alternative<FramingError>(framer.next()));
  framer.feed(kGet);
  const auto again = framer.next();
  ASSERT_TRUE(std::holds_alternative<FramingError>(again));
  EXPECT_EQ(std::get<FramingError>(again).status, 400);
}

// cpp-httplib's request processing over the bytes of one framed request, as connections.cpp
// hands it: the body its handler got and how many bytes it read
class StringStream : public httplib::Stream {
 public:
  explicit StringStream(std::string in) : in_(std::move(in)) {}
  bool is_readable() const override { return pos_ < in_.size(); }
  bool is_writable() const override { return true; }
  ssize_t read(char* ptr, size_t size) override {
    const std::size_t n = std::min(size, in_.size() - pos_);
    std::memcpy(ptr, in_.data() + pos_, n);
    pos_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    out_.append(ptr, size);
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 1;
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    ip = "127.0.0.1";
    port = 2;
  }
  socket_t socket() const override { return -1; }
  std::size_t consumed() const { return pos_; }
  const std::string& written() const { return out_; }

 private:
  std::string in_, out_;
  std::size_t pos_ = 0;
};

class Router : public httplib::Server {
 public:
  Router() {
    Post("/api/v1/robots/r1/sync", [this](const httplib::Request& req, httplib::Response& res) {
      body = req.body;
      res.set_content("{}", "application/json");
    });
  }
  bool serve(httplib::Stream& s) {
    bool closed = false;
    return process_request(s, false, closed, nullptr);
  }
  std::string body = "(not called)";
};

TEST(HttpFramer, CppHttplibReadsWhatComesOutExactly) {
  for (const std::string& text : {kPost, kChunked}) {
    const Framed f = frame({text});
    ASSERT_EQ(f.requests.size(), 1u) << describe(f);
    const std::string bytes = f.requests[0].head + f.requests[0].body;
    StringStream stream(bytes);
    Router router;
    ASSERT_TRUE(router.serve(stream));
    EXPECT_EQ(stream.written().rfind("HTTP/1.1 200", 0), 0u) << stream.written();
    EXPECT_EQ(router.body, "{\"a\": 1}");
    EXPECT_EQ(stream.consumed(), bytes.size());  // no byte left for the next request, none more
  }
}

TEST(HttpFramer, NothingBeyondARequestsWorthIsHeld) {
  // whatever the request, while it is incomplete the framer holds at most max_request_bytes
  HttpFramer framer(kLimits);
  framer.feed("POST /x HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n");
  std::size_t most = 0;
  // 1-byte chunks until the framer refuses them (their framing passes 16 KiB after some 3300:
  // 100000 is only a bound on the loop)
  for (int i = 0; i < 100000; ++i) {
    framer.feed("1\r\nb\r\n");
    const auto r = framer.next();
    if (!std::holds_alternative<HttpFramer::NeedMore>(r)) break;
    most = std::max(most, framer.buffered());
  }
  EXPECT_LE(most, framer.max_request_bytes());
  EXPECT_GT(most, 0u);
}

}  // namespace
}  // namespace pss
