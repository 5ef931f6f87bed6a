// Fuzz target: the HTTP request framer. Every input is the bytes a client sends on one
// connection, fed whole, byte by byte and in pieces of 1 to 16 bytes (the size from the first
// byte). Properties: the three give the same requests and the same error; an error is one of the
// framer's statuses; while a request is incomplete the framer holds no more than a request's
// worth; each request is within the limits, and framed again it comes out the same, whole.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_util.hpp"
#include "pss/server/http_framer.hpp"

namespace {

// small limits, so that inputs of a few KiB pass them (the code is the same for any limits)
constexpr pss::HttpFramer::Limits kLimits{512, 2048};

struct Framed {
  std::vector<pss::FramedRequest> requests;
  std::optional<pss::FramingError> error;
};

// feeds `text` in pieces of `piece` bytes (0: all at once), taking out every request
Framed frame(std::string_view text, std::size_t piece) {
  pss::HttpFramer framer(kLimits);
  Framed out;
  for (std::size_t at = 0; at < text.size() && !out.error;) {
    const std::size_t n = piece == 0 ? text.size() : std::min(piece, text.size() - at);
    framer.feed(text.substr(at, n));
    at += n;
    for (;;) {
      pss::HttpFramer::Result r = framer.next();
      if (auto* request = std::get_if<pss::FramedRequest>(&r)) {
        out.requests.push_back(std::move(*request));
        continue;
      }
      if (auto* error = std::get_if<pss::FramingError>(&r)) {
        out.error = *error;
        const int s = error->status;
        PSS_FUZZ_CHECK(s == 400 || s == 411 || s == 413 || s == 431 || s == 501);
        PSS_FUZZ_CHECK(!error->message.empty());
      } else {
        PSS_FUZZ_CHECK(framer.buffered() <= framer.max_request_bytes());
      }
      break;
    }
  }
  return out;
}

bool same(const Framed& a, const Framed& b) {
  if (a.requests.size() != b.requests.size() || a.error.has_value() != b.error.has_value())
    return false;
  for (std::size_t i = 0; i < a.requests.size(); ++i)
    if (a.requests[i].head != b.requests[i].head || a.requests[i].body != b.requests[i].body)
      return false;
  return !a.error || a.error->status == b.error->status;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const Framed whole = frame(text, 0);
  PSS_FUZZ_CHECK(same(whole, frame(text, 1)));
  if (size > 0) PSS_FUZZ_CHECK(same(whole, frame(text, 1 + data[0] % 16)));

  for (const auto& r : whole.requests) {
    // within the limits: the head is the header less its Transfer-Encoding and Expect fields,
    // plus for chunks a Content-Length line shorter than the Transfer-Encoding line it replaces
    PSS_FUZZ_CHECK(r.head.size() <= kLimits.max_header_bytes);
    PSS_FUZZ_CHECK(r.head.size() >= 4 && r.head.compare(r.head.size() - 4, 4, "\r\n\r\n") == 0);
    PSS_FUZZ_CHECK(r.body.size() <= kLimits.max_body_bytes);
    // the form cpp-httplib is given frames to itself: one request, the same, nothing left
    pss::HttpFramer again(kLimits);
    again.feed(r.head + r.body);
    pss::HttpFramer::Result re = again.next();
    const auto* same_request = std::get_if<pss::FramedRequest>(&re);
    PSS_FUZZ_CHECK(same_request != nullptr);
    PSS_FUZZ_CHECK(same_request->head == r.head && same_request->body == r.body);
    PSS_FUZZ_CHECK(again.buffered() == 0);
  }
  return 0;
}
