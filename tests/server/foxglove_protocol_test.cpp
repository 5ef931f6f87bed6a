// The Foxglove WebSocket protocol's bytes: the binary frames little endian as the protocol has
// them, robot times as sec/nsec that read back as the same double, the server's JSON operations,
// and what a client's frame becomes (subscribe, unsubscribe, or a refusal that says why and,
// for a malformed frame, closes).
#include "pss/server/foxglove_protocol.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

namespace pss::foxglove {
namespace {

std::string bytes_of(const char* data, std::size_t n) {
  return std::string(data, n);
}

Refusal refusal(const ClientMessage& m) {
  const auto* r = std::get_if<Refusal>(&m);
  return r != nullptr ? *r : Refusal{"(not a refusal)", false};
}

TEST(FoxgloveProtocol, MessageDataAndTimeFramesAreLittleEndian) {
  const auto h = message_data_header(0x01020304u, 0x1122334455667788ull);
  EXPECT_EQ(bytes_of(h.data(), h.size()),
            std::string("\x01\x04\x03\x02\x01\x88\x77\x66\x55\x44\x33\x22\x11", 13));
  const auto t = time_frame(0x0102030405060708ull);
  EXPECT_EQ(bytes_of(t.data(), t.size()), std::string("\x02\x08\x07\x06\x05\x04\x03\x02\x01", 9));
}

TEST(FoxgloveProtocol, RobotTimesReadBackAsTheSameDouble) {
  // Unix times (about 1.7e9 s, a double's step there is 238 ns), small robot times, whole seconds
  for (const double t : {1700000000.123456789, 1766412321.9999999, 120.25, 0.5, 7.0, 1e-9}) {
    const auto [sec, nsec] = time_parts(t);
    EXPECT_LT(nsec, 1000000000u);
    char text[64];
    std::snprintf(text, sizeof text, "%llu.%09u", static_cast<unsigned long long>(sec), nsec);
    EXPECT_EQ(std::stod(text), t) << text;
    EXPECT_EQ(to_nanoseconds(t), sec * 1000000000ull + nsec);
  }
  // before 0, not a number, beyond what u64 nanoseconds hold
  EXPECT_EQ(to_nanoseconds(-3.0), 0u);
  EXPECT_EQ(to_nanoseconds(std::numeric_limits<double>::quiet_NaN()), 0u);
  EXPECT_EQ(to_nanoseconds(1e30), std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(to_nanoseconds(std::numeric_limits<double>::infinity()),
            std::numeric_limits<std::uint64_t>::max());
}

TEST(FoxgloveProtocol, ServerOperationsAreTheProtocolsJson) {
  const auto info = nlohmann::json::parse(server_info("pss", {"time"}, "s1"));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "pss");
  EXPECT_EQ(info["capabilities"], nlohmann::json({"time"}));
  EXPECT_EQ(info["supportedEncodings"], nlohmann::json({"json"}));
  EXPECT_EQ(info["sessionId"], "s1");

  const auto ad = nlohmann::json::parse(advertise({{7, "/tf", "foxglove.FrameTransforms", "{}"}}));
  EXPECT_EQ(ad["op"], "advertise");
  ASSERT_EQ(ad["channels"].size(), 1u);
  EXPECT_EQ(ad["channels"][0], nlohmann::json({{"id", 7},
                                               {"topic", "/tf"},
                                               {"encoding", "json"},
                                               {"schemaName", "foxglove.FrameTransforms"},
                                               {"schema", "{}"},
                                               {"schemaEncoding", "jsonschema"}}));
  EXPECT_EQ(nlohmann::json::parse(unadvertise({3, 4})),
            nlohmann::json({{"op", "unadvertise"}, {"channelIds", {3, 4}}}));
  // a client's bytes quoted back: invalid UTF-8 replaced, not thrown on
  const auto st = nlohmann::json::parse(status(StatusLevel::error, "unknown op \"\xff\""));
  EXPECT_EQ(st["op"], "status");
  EXPECT_EQ(st["level"], 2);
}

TEST(FoxgloveProtocol, SubscribeAndUnsubscribeAreRead) {
  const auto s = parse_text(
      R"({"op": "subscribe", "subscriptions": [{"id": 0, "channelId": 3}, {"id": 4294967295, "channelId": 1}]})");
  ASSERT_TRUE(std::holds_alternative<Subscribe>(s)) << refusal(s).message;
  EXPECT_EQ(std::get<Subscribe>(s).subscriptions,
            (std::vector<std::pair<std::uint32_t, std::uint32_t>>{{0, 3}, {4294967295u, 1}}));
  const auto u = parse_text(R"({"op": "unsubscribe", "subscriptionIds": [0, 9]})");
  ASSERT_TRUE(std::holds_alternative<Unsubscribe>(u)) << refusal(u).message;
  EXPECT_EQ(std::get<Unsubscribe>(u).subscriptions, (std::vector<std::uint32_t>{0, 9}));
}

TEST(FoxgloveProtocol, AMalformedFrameCloses) {
  for (const char* text : {"not json{", "[1, 2]", "\"subscribe\"", "{}", R"({"op": 3})", ""}) {
    const Refusal r = refusal(parse_text(text));
    EXPECT_TRUE(r.close) << text;
    EXPECT_EQ(r.message.rfind("malformed message: ", 0), 0u) << r.message;
  }
  EXPECT_TRUE(refusal(parse_binary("")).close);
}

TEST(FoxgloveProtocol, WhatTheServerDoesNotDoIsRefusedWithoutClosing) {
  const auto says = [](const ClientMessage& m, const std::string& text) {
    const Refusal r = refusal(m);
    EXPECT_FALSE(r.close) << r.message;
    EXPECT_NE(r.message.find(text), std::string::npos) << r.message;
  };
  says(parse_text(R"({"op": "advertise", "channels": []})"), "does not support clientPublish");
  says(parse_text(R"({"op": "getParameters", "parameterNames": []})"),
       "does not support parameters");
  says(parse_text(R"({"op": "fetchAsset", "uri": "x", "requestId": 1})"),
       "does not support assets");
  says(parse_text(R"({"op": "dance"})"), "unknown op \"dance\"");
  says(parse_binary(std::string("\x01\x01\x00\x00\x00{}", 7)), "does not support clientPublish");
  says(parse_binary(std::string("\x02\x01\x00\x00\x00", 5)), "does not support services");
  says(parse_binary("\x07"), "unknown binary opcode 7");
  // ids that are no u32, fields of the wrong type, too many entries
  says(
      parse_text(
          R"({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": 2}, {"id": -1, "channelId": 2}]})"),
      "subscriptions[1]");
  says(parse_text(R"({"op": "subscribe", "subscriptions": [{"id": 4294967296, "channelId": 2}]})"),
       "subscriptions[0]");
  says(parse_text(R"({"op": "subscribe", "subscriptions": [{"id": 1.5, "channelId": 2}]})"),
       "subscriptions[0]");
  says(parse_text(R"({"op": "subscribe", "subscriptions": {"id": 1}})"), "expected an array");
  says(parse_text(R"({"op": "unsubscribe", "subscriptionIds": ["a"]})"), "subscriptionIds[0]");
  nlohmann::json many = nlohmann::json::array();
  for (std::size_t i = 0; i <= kMaxSubscriptions; ++i)
    many.push_back({{"id", i}, {"channelId", 1}});
  says(parse_text(nlohmann::json{{"op", "subscribe"}, {"subscriptions", many}}.dump()),
       "at most 4096");
}

}  // namespace
}  // namespace pss::foxglove
