// The MJPEG (multipart/x-mixed-replace) parser of the stream tests and the stream load tool: parts
// split at any byte, several parts in one chunk, bodies that hold the delimiter or any byte, and
// malformed input (no boundary, bad headers, no Content-Length, a truncated part) as an error with
// its reason, never a crash or unbounded buffering.
#include "load/mjpeg_parser.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include "gtest/gtest.h"

namespace pss::test {
namespace {

// one part as frame_routes.cpp writes it
std::string part(const std::string& body, const std::string& headers = "") {
  return "--pssframe\r\nContent-Type: image/jpeg\r\nContent-Length: " +
         std::to_string(body.size()) + "\r\n" + headers + "\r\n" + body + "\r\n";
}

// bodies with the bytes a JPEG may hold: NUL, 0xFF, CRLFs, the delimiter itself
std::vector<std::string> bodies() {
  return {std::string("\xFF\xD8\xFF\xE0\0\x10JFIF\0\xFF\xD9", 14),
          "\r\n--pssframe\r\nContent-Length: 3\r\n\r\nabc\r\n\r\n", std::string(3000, '\xFF'), ""};
}

// feeds `stream` whole and returns the parser (its error, if any, in error())
MjpegParser fed(const std::string& stream) {
  MjpegParser parser("pssframe");
  parser.feed(stream.data(), stream.size());
  return parser;
}

TEST(MjpegParser, PartsSplitOneByteAtATimeComeOutWholeWhenTheirLastByteArrives) {
  const auto b = bodies();
  std::string stream;
  std::vector<std::size_t> ends;  // offsets just past each part
  for (std::size_t i = 0; i < b.size(); ++i) {
    stream += part(b[i], "X-Timestamp: " + std::to_string(i) + ".5\r\n");
    ends.push_back(stream.size());
  }
  MjpegParser parser("pssframe");
  std::vector<MjpegPart> got;
  for (std::size_t i = 0; i < stream.size(); ++i) {
    ASSERT_TRUE(parser.feed(&stream[i], 1)) << "at byte " << i << ": " << parser.error();
    auto parts = parser.take();
    const bool last_byte_of_a_part = std::find(ends.begin(), ends.end(), i + 1) != ends.end();
    ASSERT_EQ(parts.size(), last_byte_of_a_part ? 1u : 0u) << "at byte " << i;
    for (auto& p : parts) got.push_back(std::move(p));
  }
  ASSERT_EQ(got.size(), b.size());
  for (std::size_t i = 0; i < b.size(); ++i) {
    EXPECT_EQ(got[i].body, b[i]) << "part " << i;
    EXPECT_EQ(got[i].headers["content-type"], "image/jpeg");
    EXPECT_EQ(got[i].headers["content-length"], std::to_string(b[i].size()));
    EXPECT_EQ(got[i].headers["x-timestamp"], std::to_string(i) + ".5");
  }
  EXPECT_TRUE(parser.finish()) << parser.error();
}

TEST(MjpegParser, EverySplitIntoTwoChunksGivesTheSameParts) {
  const std::string stream = part("first body") + part(bodies()[1]);
  for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
    MjpegParser parser("pssframe");
    ASSERT_TRUE(parser.feed(stream.data(), cut)) << cut << ": " << parser.error();
    auto parts = parser.take();
    ASSERT_TRUE(parser.feed(stream.data() + cut, stream.size() - cut))
        << cut << ": " << parser.error();
    for (auto& p : parser.take()) parts.push_back(std::move(p));
    ASSERT_EQ(parts.size(), 2u) << "split at " << cut;
    EXPECT_EQ(parts[0].body, "first body");
    EXPECT_EQ(parts[1].body, bodies()[1]);
    EXPECT_TRUE(parser.finish()) << parser.error();
  }
}

TEST(MjpegParser, SeveralPartsInOneChunkComeOutInOrder) {
  std::string stream;
  for (int i = 0; i < 5; ++i) stream += part("frame " + std::to_string(i));
  stream += part("");  // an empty body is a part too
  MjpegParser parser("pssframe");
  ASSERT_TRUE(parser.feed(stream.data(), stream.size())) << parser.error();
  const auto parts = parser.take();
  ASSERT_EQ(parts.size(), 6u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(parts[i].body, "frame " + std::to_string(i));
  EXPECT_EQ(parts[5].body, "");
  EXPECT_TRUE(parser.take().empty());  // taken once
  EXPECT_TRUE(parser.finish());
}

TEST(MjpegParser, HeaderNamesAnyCaseValuesTrimmed) {
  const std::string stream =
      "--pssframe\r\ncontent-LENGTH:\t 4 \r\nX-Timestamp:12.25\r\n\r\nabcd\r\n";
  MjpegParser parser = fed(stream);
  EXPECT_TRUE(parser.error().empty()) << parser.error();
  const auto parts = parser.take();
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts[0].body, "abcd");
  EXPECT_EQ(parts[0].headers.at("x-timestamp"), "12.25");
}

// the body is Content-Length bytes: a delimiter inside it is body, and a boundary-delimited part
// (no Content-Length, the body up to the next delimiter) is not read but named as the error
TEST(MjpegParser, ContentLengthDecidesTheBodyAndAPartWithoutItIsAnError) {
  MjpegParser with_length = fed(part(bodies()[1]));
  const auto parts = with_length.take();
  ASSERT_EQ(parts.size(), 1u) << with_length.error();
  EXPECT_EQ(parts[0].body, bodies()[1]);

  MjpegParser delimited =
      fed("--pssframe\r\nContent-Type: image/jpeg\r\n\r\nabc\r\n--pssframe\r\n");
  EXPECT_EQ(delimited.error(), "a part without Content-Length");
  EXPECT_TRUE(delimited.take().empty());
}

TEST(MjpegParser, AMissingOrOtherBoundaryIsAnError) {
  for (const std::string stream : {
           "Content-Length: 3\r\n\r\nabc\r\n",                  // no delimiter line
           "--otherframe\r\nContent-Length: 3\r\n\r\nabc\r\n",  // another boundary
           "--pssframes\r\nContent-Length: 3\r\n\r\nabc\r\n",   // the boundary and more
           "\r\n\r\n",                                          // nothing before the blank line
       }) {
    MjpegParser parser = fed(stream);
    EXPECT_EQ(parser.error(), "a part does not start with the boundary") << stream;
    EXPECT_TRUE(parser.take().empty());
  }
  // a second part without its delimiter: the first comes out, then the error
  MjpegParser parser = fed(part("ok") + "Content-Length: 2\r\n\r\nno\r\n");
  EXPECT_EQ(parser.take().size(), 1u);
  EXPECT_EQ(parser.error(), "a part does not start with the boundary");
}

TEST(MjpegParser, BadHeadersAreErrors) {
  EXPECT_EQ(fed("--pssframe\r\nContent-Length 3\r\n\r\nabc\r\n").error(),
            "a header line without a colon");
  for (const std::string length : {"", "abc", "3x", "-1", "99999999999999999999", "67108865"}) {
    EXPECT_EQ(fed("--pssframe\r\nContent-Length: " + length + "\r\n\r\nabc\r\n").error(),
              "a bad Content-Length")
        << "'" << length << "'";
  }
  // a body longer than its Content-Length says: what follows it is not the CRLF
  EXPECT_EQ(fed("--pssframe\r\nContent-Length: 2\r\n\r\nabc\r\n").error(),
            "a body not followed by CRLF");
}

// the head of a part never ends: the parser gives up at 8 KiB instead of buffering on
TEST(MjpegParser, HeadersThatNeverEndAreAnErrorNotUnboundedBuffering) {
  MjpegParser parser("pssframe");
  const std::string junk(1000, 'x');
  bool ok = true;
  int chunks = 0;
  while (ok && chunks < 100) ok = parser.feed(junk.data(), junk.size()), ++chunks;
  EXPECT_FALSE(ok);
  EXPECT_EQ(chunks, 9);  // a head under 8192 bytes is waited for: the 9th kilobyte is too many
  EXPECT_EQ(parser.error(), "headers too long");
}

TEST(MjpegParser, ATruncatedPartIsAnErrorAtTheEndOfTheStream) {
  const std::string whole = part("0123456789");
  // cut inside the delimiter, the headers, the body and before the closing CRLF
  for (const std::size_t cut :
       {std::size_t{3}, std::size_t{20}, whole.size() - 7, whole.size() - 1}) {
    MjpegParser parser("pssframe");
    EXPECT_TRUE(parser.feed(whole.data(), cut)) << parser.error();
    EXPECT_TRUE(parser.take().empty()) << "cut at " << cut;
    EXPECT_FALSE(parser.finish()) << "cut at " << cut;
    EXPECT_EQ(parser.error(), "the stream ended inside a part");
  }
  // a stream that ends between parts is whole
  MjpegParser parser = fed(whole + whole);
  EXPECT_EQ(parser.take().size(), 2u);
  EXPECT_TRUE(parser.finish()) << parser.error();
}

TEST(MjpegParser, AfterAnErrorEveryFeedFailsWithTheFirstReason) {
  MjpegParser parser = fed("--pssframe\r\nno colon\r\n\r\n");
  EXPECT_EQ(parser.error(), "a header line without a colon");
  const std::string good = part("fine");
  EXPECT_FALSE(parser.feed(good.data(), good.size()));
  EXPECT_TRUE(parser.take().empty());
  EXPECT_FALSE(parser.finish());
  EXPECT_EQ(parser.error(), "a header line without a colon");
}

}  // namespace
}  // namespace pss::test
