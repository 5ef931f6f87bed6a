// An incremental parser of multipart/x-mixed-replace streams as PSS and ROS web_video_server send
// them: "--BOUNDARY\r\n", part headers, a blank line, Content-Length bytes of body, "\r\n".
// Bytes go in as they arrive (any split); whole parts come out. Only parts with a Content-Length
// are read (PSS and web_video_server send it); one without is an error, as is any other
// malformed input, and finish() tells a stream that ended inside a part. Used by the stream tests
// and the stream load tool; tested by mjpeg_parser_test.cpp.
#pragma once

#include <cctype>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pss::test {

struct MjpegPart {
  std::map<std::string, std::string> headers;  // names in lower case
  std::string body;
};

class MjpegParser {
 public:
  explicit MjpegParser(std::string boundary) : boundary_("--" + std::move(boundary)) {}

  // Feeds bytes; returns false once the stream is malformed (error() says why).
  bool feed(const char* data, std::size_t size) {
    if (!error_.empty()) return false;
    buffer_.append(data, size);
    for (;;) {
      if (!length_) {
        // a part's delimiter and headers, up to the blank line
        const auto end = buffer_.find("\r\n\r\n");
        if (end == std::string::npos) return buffer_.size() < 8192 || fail("headers too long");
        const std::string head = buffer_.substr(0, end);
        buffer_.erase(0, end + 4);
        std::size_t pos = head.find("\r\n");
        if (head.compare(0, pos, boundary_) != 0)
          return fail("a part does not start with the boundary");
        part_ = MjpegPart{};
        while (pos != std::string::npos) {
          const std::size_t next = head.find("\r\n", pos + 2);
          const std::string line =
              head.substr(pos + 2, next == std::string::npos ? std::string::npos : next - pos - 2);
          const auto colon = line.find(':');
          if (colon == std::string::npos) return fail("a header line without a colon");
          std::string name = line.substr(0, colon);
          for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
          std::string value = line.substr(colon + 1);
          while (!value.empty() && (value.front() == ' ' || value.front() == '\t'))
            value.erase(0, 1);
          while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.pop_back();
          part_.headers[name] = value;
          pos = next;
        }
        const auto it = part_.headers.find("content-length");
        if (it == part_.headers.end()) return fail("a part without Content-Length");
        char* rest = nullptr;
        const unsigned long long n = std::strtoull(it->second.c_str(), &rest, 10);
        if (rest == it->second.c_str() || *rest != '\0' || n > (64u << 20))
          return fail("a bad Content-Length");
        length_ = static_cast<std::size_t>(n);
      }
      // the body and its closing CRLF
      if (buffer_.size() < *length_ + 2) return true;
      part_.body = buffer_.substr(0, *length_);
      if (buffer_.compare(*length_, 2, "\r\n") != 0) return fail("a body not followed by CRLF");
      buffer_.erase(0, *length_ + 2);
      length_.reset();
      parts_.push_back(std::move(part_));
    }
  }

  // At the end of the stream: false (error() says why) when it ended inside a part or was
  // malformed; true when every byte fed belongs to a whole part.
  bool finish() {
    if (!error_.empty()) return false;
    if (length_ || !buffer_.empty()) return fail("the stream ended inside a part");
    return true;
  }

  // the parts completed since the last call
  std::vector<MjpegPart> take() {
    std::vector<MjpegPart> out;
    out.swap(parts_);
    return out;
  }
  const std::string& error() const { return error_; }

 private:
  bool fail(const char* why) {
    error_ = why;
    return false;
  }

  std::string boundary_;
  std::string buffer_;
  std::optional<std::size_t> length_;  // of the body being read, once its headers are in
  MjpegPart part_;
  std::vector<MjpegPart> parts_;
  std::string error_;
};

}  // namespace pss::test
