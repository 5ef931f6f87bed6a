// A plain Foxglove WebSocket client for the tests (Boost.Beast; frames read on a thread of its own,
// every wait for one bounded by a timeout): connects with the subprotocol, reads text operations
// and binary frames, subscribes by topic, sends whatever a test wants to send.
#pragma once

// <utility> before asio: Boost 1.74's awaitable.hpp uses std::exchange without including it
// clang-format off
#include <utility>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
// clang-format on

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <future>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace pss::test {

// one frame from the server
struct WsFrame {
  bool binary = false;
  std::string bytes;
  nlohmann::json op() const { return nlohmann::json::parse(bytes, nullptr, false); }
  // message data: 0x01 | u32 subscription | u64 ns | payload
  bool is_message() const { return binary && bytes.size() >= 13 && bytes[0] == 0x01; }
  std::uint32_t subscription() const { return static_cast<std::uint32_t>(le(1, 4)); }
  std::uint64_t timestamp() const { return le(5, 8); }
  nlohmann::json payload() const { return nlohmann::json::parse(bytes.substr(13)); }
  bool is_time() const { return binary && bytes.size() == 9 && bytes[0] == 0x02; }

 private:
  std::uint64_t le(std::size_t at, std::size_t n) const {
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i)
      v |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[at + i])) << (8 * i);
    return v;
  }
};

class WsClient {
 public:
  // connects to 127.0.0.1:port offering `subprotocol` (none when empty); ok() says whether the
  // handshake passed. Frames are read from then on by a thread of its own.
  explicit WsClient(int port, const std::string& subprotocol = "foxglove.websocket.v1") : ws_(io_) {
    namespace beast = boost::beast;
    boost::system::error_code ec;
    ws_.next_layer().connect(
        {boost::asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)}, ec);
    if (ec) return;
    ws_.set_option(beast::websocket::stream_base::decorator(
        [subprotocol](beast::websocket::request_type& req) {
          if (!subprotocol.empty())
            req.set(beast::http::field::sec_websocket_protocol, subprotocol);
        }));
    ws_.read_message_max(64u << 20);
    beast::websocket::response_type res;
    ws_.handshake(res, "127.0.0.1:" + std::to_string(port), "/", ec);
    ok_ = !ec;
    protocol_ = std::string(res[beast::http::field::sec_websocket_protocol]);
    if (!ok_) return;
    read_next();
    thread_ = std::thread([this] { io_.run(); });
  }
  ~WsClient() {
    boost::asio::post(io_, [this] {
      boost::system::error_code ignored;
      ws_.next_layer().close(ignored);
    });
    if (thread_.joinable()) thread_.join();
  }
  WsClient(const WsClient&) = delete;
  WsClient& operator=(const WsClient&) = delete;

  bool ok() const { return ok_; }
  const std::string& protocol() const { return protocol_; }

  // the next frame within `seconds`, or nothing: none came, or the connection ended (ended(),
  // with the server's close reason when it closed)
  std::optional<WsFrame> read(double seconds = 10.0) {
    std::unique_lock lock(mutex_);
    wake_.wait_for(lock, std::chrono::duration<double>(seconds),
                   [&] { return !frames_.empty() || ended_; });
    if (frames_.empty()) return std::nullopt;
    WsFrame f = std::move(frames_.front());
    frames_.pop_front();
    return f;
  }
  // whether the connection ended within `seconds` (frames still unread are passed over)
  bool ended(double seconds = 0.0) {
    std::unique_lock lock(mutex_);
    return wake_.wait_for(lock, std::chrono::duration<double>(seconds), [&] { return ended_; });
  }
  boost::beast::websocket::close_reason close_reason() {
    const std::lock_guard lock(mutex_);
    return reason_;
  }
  // the next text operation `op` within `seconds`, passing over binary frames
  std::optional<nlohmann::json> read_op(const std::string& op, double seconds = 10.0) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    for (;;) {
      const double left =
          std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
      if (left <= 0.0) return std::nullopt;
      const auto f = read(left);
      if (!f) return std::nullopt;
      if (f->binary) continue;
      auto j = f->op();
      if (j.is_object() && j["op"] == op) return j;
      other_ops.push_back(j);
    }
  }
  // reads until the server's advertise of `topic` and returns its channel id (0: none came)
  std::uint32_t channel(const std::string& topic, double seconds = 10.0) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    for (;;) {
      if (const auto it = channels.find(topic); it != channels.end()) return it->second;
      const double left =
          std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
      if (left <= 0.0) return 0;
      const auto ad = read_op("advertise", left);
      if (!ad) return 0;
      for (const auto& c : (*ad)["channels"]) {
        channels[c["topic"].get<std::string>()] = c["id"].get<std::uint32_t>();
        advertised.push_back(c);
      }
    }
  }
  bool subscribe(std::uint32_t id, std::uint32_t channel) {
    return send(nlohmann::json{{"op", "subscribe"},
                               {"subscriptions", {{{"id", id}, {"channelId", channel}}}}}
                    .dump(),
                false);
  }
  // sends one frame; whether it was written within 10 s
  bool send(const std::string& bytes, bool binary) {
    auto done = std::make_shared<std::promise<bool>>();
    auto result = done->get_future();
    auto data = std::make_shared<std::string>(bytes);
    boost::asio::post(io_, [this, done, data, binary] {
      ws_.binary(binary);
      ws_.async_write(
          boost::asio::buffer(*data),
          [done, data](boost::system::error_code ec, std::size_t) { done->set_value(!ec); });
    });
    return result.wait_for(std::chrono::seconds(10)) == std::future_status::ready && result.get();
  }

  std::map<std::string, std::uint32_t> channels;  // topic -> id, as advertised so far
  std::vector<nlohmann::json> advertised;
  std::vector<nlohmann::json> other_ops;  // text operations read past by read_op

 private:
  void read_next() {
    ws_.async_read(buffer_, [this](boost::system::error_code ec, std::size_t) {
      const std::lock_guard lock(mutex_);
      if (ec) {
        ended_ = true;
        reason_ = ws_.reason();
      } else {
        frames_.push_back({ws_.got_binary(), boost::beast::buffers_to_string(buffer_.data())});
        buffer_.consume(buffer_.size());
      }
      wake_.notify_all();
      if (!ec) read_next();
    });
  }

  boost::asio::io_context io_;
  boost::beast::websocket::stream<boost::asio::ip::tcp::socket> ws_;
  boost::beast::flat_buffer buffer_;
  bool ok_ = false;
  std::string protocol_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<WsFrame> frames_;
  bool ended_ = false;
  boost::beast::websocket::close_reason reason_;
};

}  // namespace pss::test
