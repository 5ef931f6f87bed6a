// The Foxglove WebSocket protocol (subprotocol foxglove.websocket.v1) as bytes, without the
// network: the server's JSON operations (serverInfo, advertise, unadvertise, status), its binary
// frames (message data: 0x01 | u32 subscription id | u64 timestamp ns | payload; time: 0x02 |
// u64 timestamp ns; little endian) and the parser of what a client sends. The parser takes any
// bytes and never throws: a client's frame is a subscribe, an unsubscribe, or a refusal with the
// message to tell the client, and whether the frame is so broken that the connection closes.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace pss::foxglove {

inline constexpr std::string_view kSubprotocol = "foxglove.websocket.v1";

// subscriptions one subscribe may carry, and a client may hold
inline constexpr std::size_t kMaxSubscriptions = 4096;

// One advertised channel: a topic, its JSON schema and the encoding of its messages (json).
struct Channel {
  std::uint32_t id = 0;
  std::string topic;
  std::string schema_name;  // "foxglove.Grid", ...
  std::string schema;       // the JSON schema's text
};

enum class StatusLevel { info = 0, warning = 1, error = 2 };

// the server's JSON operations
std::string server_info(std::string_view name, const std::vector<std::string>& capabilities,
                        std::string_view session_id);
std::string advertise(const std::vector<Channel>& channels);
std::string unadvertise(const std::vector<std::uint32_t>& channel_ids);
std::string status(StatusLevel level, std::string_view message);

// the 13 bytes before a message's payload
using MessageHeader = std::array<char, 13>;
MessageHeader message_data_header(std::uint32_t subscription, std::uint64_t timestamp_ns);
// a whole time frame (capability "time": the server's clock)
using TimeFrame = std::array<char, 9>;
TimeFrame time_frame(std::uint64_t timestamp_ns);

// Robot time in seconds as the protocol's nanoseconds: sec * 10^9 + nsec of time_parts(); times
// before 0 are 0, times past the last u64 nanosecond that one.
std::uint64_t to_nanoseconds(double seconds);
// {sec, nsec} of the time type (the nanoseconds rounded, nsec in 0..999999999), as above
std::pair<std::uint64_t, std::uint32_t> time_parts(double seconds);

// What a client's frame asks.
struct Subscribe {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> subscriptions;  // (subscription, channel)
};
struct Unsubscribe {
  std::vector<std::uint32_t> subscriptions;
};
// A frame the server does not do: `message` tells the client why (a status message), and when
// `close` the frame is malformed (not a JSON object with an "op") and the connection closes.
struct Refusal {
  std::string message;
  bool close = false;
};
using ClientMessage = std::variant<Subscribe, Unsubscribe, Refusal>;

// A text frame: a JSON object whose "op" is subscribe or unsubscribe, with the fields the
// protocol gives them; another op of the protocol (advertise, getParameters, ...) is refused as
// one this server does not support (no capability for it), an unknown op as unknown.
ClientMessage parse_text(std::string_view text);
// A binary frame: client message data (clientPublish) and service calls are refused, as is any
// other opcode.
ClientMessage parse_binary(std::string_view bytes);

}  // namespace pss::foxglove
