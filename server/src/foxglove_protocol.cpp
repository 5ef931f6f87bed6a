// The Foxglove WebSocket protocol's bytes (see foxglove_protocol.hpp).
#include "pss/server/foxglove_protocol.hpp"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

namespace pss::foxglove {

namespace {

using Json = nlohmann::json;

template <std::size_t N>
void put_le(char* out, std::uint64_t v) {
  for (std::size_t i = 0; i < N; ++i) out[i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}

// a value that must be an id: an integer 0..2^32-1
bool as_id(const Json& v, std::uint32_t& out) {
  if (!v.is_number_integer()) return false;
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > std::numeric_limits<std::uint32_t>::max()) return false;
    out = static_cast<std::uint32_t>(u);
    return true;
  }
  const auto i = v.get<std::int64_t>();
  if (i < 0 || i > std::numeric_limits<std::uint32_t>::max()) return false;
  out = static_cast<std::uint32_t>(i);
  return true;
}

// an object's field that must be an id
bool field_id(const Json& object, const char* key, std::uint32_t& out) {
  const auto it = object.find(key);
  return it != object.end() && as_id(*it, out);
}

// an array field of at most kMaxSubscriptions entries, or the refusal saying what is wrong
const Json* read_array(const Json& j, const char* op, const char* key, Refusal& refusal) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array()) {
    refusal.message = std::string(op) + ": expected an array \"" + key + "\"";
    return nullptr;
  }
  if (it->size() > kMaxSubscriptions) {
    refusal.message = std::string(op) + ": \"" + key + "\" has " + std::to_string(it->size()) +
                      " entries, at most " + std::to_string(kMaxSubscriptions);
    return nullptr;
  }
  return &*it;
}

ClientMessage parse_subscribe(const Json& j) {
  Refusal refusal;
  const Json* list = read_array(j, "subscribe", "subscriptions", refusal);
  if (list == nullptr) return refusal;
  Subscribe s;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const Json& entry = (*list)[i];
    std::uint32_t id = 0, channel = 0;
    if (!entry.is_object() || !field_id(entry, "id", id) || !field_id(entry, "channelId", channel))
      return Refusal{"subscribe: subscriptions[" + std::to_string(i) +
                     "]: expected {\"id\": 0..4294967295, \"channelId\": 0..4294967295}"};
    s.subscriptions.emplace_back(id, channel);
  }
  return s;
}

ClientMessage parse_unsubscribe(const Json& j) {
  Refusal refusal;
  const Json* list = read_array(j, "unsubscribe", "subscriptionIds", refusal);
  if (list == nullptr) return refusal;
  Unsubscribe u;
  for (std::size_t i = 0; i < list->size(); ++i) {
    std::uint32_t value = 0;
    if (!as_id((*list)[i], value))
      return Refusal{"unsubscribe: subscriptionIds[" + std::to_string(i) +
                     "]: expected an integer 0..4294967295"};
    u.subscriptions.push_back(value);
  }
  return u;
}

// the ops of the protocol a client may send, with the capability each needs
const char* capability_of(std::string_view op) {
  if (op == "advertise" || op == "unadvertise") return "clientPublish";
  if (op == "getParameters" || op == "setParameters") return "parameters";
  if (op == "subscribeParameterUpdates" || op == "unsubscribeParameterUpdates")
    return "parametersSubscribe";
  if (op == "subscribeConnectionGraph" || op == "unsubscribeConnectionGraph")
    return "connectionGraph";
  if (op == "fetchAsset") return "assets";
  return nullptr;
}

// a text fit to quote back: at most 64 bytes, no control characters
std::string printable(std::string_view s) {
  std::string out;
  for (const char c : s.substr(0, 64)) out += static_cast<unsigned char>(c) < 0x20 ? '?' : c;
  return out;
}

}  // namespace

std::string server_info(std::string_view name, const std::vector<std::string>& capabilities,
                        std::string_view session_id) {
  return nlohmann::ordered_json{{"op", "serverInfo"},           {"name", name},
                                {"capabilities", capabilities}, {"supportedEncodings", {"json"}},
                                {"metadata", Json::object()},   {"sessionId", session_id}}
      .dump();
}

std::string advertise(const std::vector<Channel>& channels) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const Channel& c : channels)
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", "json"},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", "jsonschema"}});
  return nlohmann::ordered_json{{"op", "advertise"}, {"channels", list}}.dump();
}

std::string unadvertise(const std::vector<std::uint32_t>& channel_ids) {
  return nlohmann::ordered_json{{"op", "unadvertise"}, {"channelIds", channel_ids}}.dump();
}

std::string status(StatusLevel level, std::string_view message) {
  // invalid UTF-8 from a client's text is replaced, not thrown on
  return nlohmann::ordered_json{
      {"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}}
      .dump(-1, ' ', false, Json::error_handler_t::replace);
}

MessageHeader message_data_header(std::uint32_t subscription, std::uint64_t timestamp_ns) {
  MessageHeader h{};
  h[0] = 0x01;
  put_le<4>(h.data() + 1, subscription);
  put_le<8>(h.data() + 5, timestamp_ns);
  return h;
}

TimeFrame time_frame(std::uint64_t timestamp_ns) {
  TimeFrame f{};
  f[0] = 0x02;
  put_le<8>(f.data() + 1, timestamp_ns);
  return f;
}

std::pair<std::uint64_t, std::uint32_t> time_parts(double seconds) {
  constexpr double kLast = 18446744073.0;  // whole seconds a u64 of nanoseconds holds
  if (!(seconds > 0.0)) return {0, 0};     // NaN too
  if (seconds >= kLast) return {18446744073ull, 709551615u};
  // the whole seconds first: seconds - sec is exact, so near 1.7e9 s the nanoseconds keep what
  // the double has (a multiple of about 238 ns) instead of the rounding of seconds * 1e9
  const double whole = std::floor(seconds);
  auto sec = static_cast<std::uint64_t>(whole);
  auto nsec = static_cast<std::uint64_t>(std::llround((seconds - whole) * 1e9));
  if (nsec >= 1000000000u) ++sec, nsec -= 1000000000u;
  if (sec > 18446744073ull || (sec == 18446744073ull && nsec > 709551615u))
    return {18446744073ull, 709551615u};
  return {sec, static_cast<std::uint32_t>(nsec)};
}

std::uint64_t to_nanoseconds(double seconds) {
  const auto [sec, nsec] = time_parts(seconds);
  return sec * 1000000000ull + nsec;
}

ClientMessage parse_text(std::string_view text) {
  const Json j = Json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded()) return Refusal{"malformed message: not JSON", true};
  if (!j.is_object()) return Refusal{"malformed message: not a JSON object", true};
  const auto op = j.find("op");
  if (op == j.end() || !op->is_string())
    return Refusal{"malformed message: no \"op\" string", true};
  const auto& name = op->get_ref<const std::string&>();
  if (name == "subscribe") return parse_subscribe(j);
  if (name == "unsubscribe") return parse_unsubscribe(j);
  if (const char* capability = capability_of(name))
    return Refusal{"op \"" + name + "\": this server does not support " + capability};
  return Refusal{"unknown op \"" + printable(name) + "\""};
}

ClientMessage parse_binary(std::string_view bytes) {
  if (bytes.empty()) return Refusal{"malformed message: an empty binary frame", true};
  switch (static_cast<unsigned char>(bytes[0])) {
    case 0x01:
      return Refusal{"client message data: this server does not support clientPublish"};
    case 0x02:
      return Refusal{"service call request: this server does not support services"};
    default:
      return Refusal{"unknown binary opcode " +
                     std::to_string(static_cast<unsigned char>(bytes[0]))};
  }
}

}  // namespace pss::foxglove
