// Fuzz target: what a Foxglove WebSocket client sends (foxglove_protocol.hpp). Every input is one
// frame, read as a text frame and as a binary one. Properties: parsing never throws; a subscribe
// or unsubscribe holds at most kMaxSubscriptions entries; a refusal always says why (a status
// message the server can send: valid JSON whatever bytes it quotes); a subscribe written back as
// the protocol has it parses to the same subscriptions.
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <variant>

#include "fuzz_util.hpp"
#include "pss/server/foxglove_protocol.hpp"

namespace {

void check(const pss::foxglove::ClientMessage& m) {
  using namespace pss::foxglove;
  if (const auto* s = std::get_if<Subscribe>(&m)) {
    PSS_FUZZ_CHECK(s->subscriptions.size() <= kMaxSubscriptions);
    nlohmann::json list = nlohmann::json::array();
    for (const auto& [id, channel] : s->subscriptions)
      list.push_back({{"id", id}, {"channelId", channel}});
    const auto again =
        parse_text(nlohmann::json{{"op", "subscribe"}, {"subscriptions", list}}.dump());
    const auto* t = std::get_if<Subscribe>(&again);
    PSS_FUZZ_CHECK(t != nullptr && t->subscriptions == s->subscriptions);
  } else if (const auto* u = std::get_if<Unsubscribe>(&m)) {
    PSS_FUZZ_CHECK(u->subscriptions.size() <= kMaxSubscriptions);
  } else {
    const auto& r = std::get<Refusal>(m);
    PSS_FUZZ_CHECK(!r.message.empty());
    const auto j = nlohmann::json::parse(status(StatusLevel::error, r.message), nullptr, false);
    PSS_FUZZ_CHECK(j.is_object() && j["op"] == "status" && j["level"] == 2);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string frame(reinterpret_cast<const char*>(data), size);
  check(pss::foxglove::parse_text(frame));
  check(pss::foxglove::parse_binary(frame));
  return 0;
}
