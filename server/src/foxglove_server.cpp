// The Foxglove WebSocket server on Boost.Beast (see foxglove_server.hpp).
#include "pss/server/foxglove_server.hpp"

// <utility> before asio: Boost 1.74's awaitable.hpp uses std::exchange without including it
// clang-format off
#include <utility>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
// clang-format on

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <list>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>
#include <unordered_map>

#include "format.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"
#include "pss/server/foxglove_messages.hpp"
#include "pss/server/foxglove_protocol.hpp"
#include "pss/server/foxglove_schemas.hpp"
#include "pss/server/metrics.hpp"
#include "pss/server/service.hpp"

namespace pss {

namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using SteadyClock = std::chrono::steady_clock;
using Seconds = std::chrono::duration<double>;
using Payload = std::shared_ptr<const std::string>;

// the robot's own plan (DESIGN.md, "Sync message": `path`). Until SyncMessage has that member this
// finds none; once it has it (a range of points with x() and y()) the scene draws the plan with
// no change here.
template <typename M>
std::vector<Eigen::Vector2d> plan_of(const M& m) {
  if constexpr (requires { m.path.begin(); }) {
    std::vector<Eigen::Vector2d> out;
    for (const auto& p : m.path) out.emplace_back(p.x(), p.y());
    return out;
  } else {
    return {};
  }
}

// latencies of frames written, with buckets fine enough for a p99 of a few ms
class LatencyHistogram {
 public:
  static constexpr std::array<double, 16> kBounds = {0.0005, 0.001, 0.002, 0.005, 0.01, 0.015,
                                                     0.02,   0.025, 0.05,  0.1,   0.25, 0.5,
                                                     1.0,    2.5,   5.0,   10.0};
  void observe(double seconds) {
    std::size_t i = 0;
    while (i < kBounds.size() && seconds > kBounds[i]) ++i;
    buckets_[i].fetch_add(1, std::memory_order_relaxed);
    sum_us_.fetch_add(static_cast<std::uint64_t>(std::max(0.0, seconds) * 1e6),
                      std::memory_order_relaxed);
  }
  void write(std::string& out, const std::string& name) const {
    std::uint64_t cumulative = 0;
    for (std::size_t i = 0; i < kBounds.size(); ++i) {
      cumulative += buckets_[i].load(std::memory_order_relaxed);
      char le[32];
      std::snprintf(le, sizeof le, "%g", kBounds[i]);  // 0.05, not 0.050000000000000003
      out += name + "_bucket{le=\"" + le + "\"} " + std::to_string(cumulative) + "\n";
    }
    cumulative += buckets_[kBounds.size()].load(std::memory_order_relaxed);
    out += name + "_bucket{le=\"+Inf\"} " + std::to_string(cumulative) + "\n";
    out += name + "_sum " + format_exact(static_cast<double>(sum_us_.load()) / 1e6) + "\n";
    out += name + "_count " + std::to_string(cumulative) + "\n";
  }

 private:
  std::array<std::atomic<std::uint64_t>, kBounds.size() + 1> buckets_{};
  std::atomic<std::uint64_t> sum_us_{0};
};

// what a channel carries
enum class Kind { map, tf, pose, scene, sync };

struct ChannelInfo {
  foxglove::Channel channel;
  Kind kind;
  std::string robot;  // pose, scene, sync
};

struct RobotChannels {
  std::uint32_t pose = 0, scene = 0, sync = 0;
  std::uint32_t slot = 0;  // the robot's number here: part of its messages' queue keys
};

// what to predict of a robot each tick
struct Wants {
  bool pose = false, scene = false, sync = false, tf = false;
};

// one robot's messages of one tick, made once for every client
struct RobotTick {
  std::string robot;
  double t = 0.0;
  std::uint64_t generation = 0;
  SteadyClock::time_point due;
  Payload tf, pose, scene, sync;
};

// one frame waiting to be written to a client
struct Outgoing {
  enum Type { text, data, time } type = text;
  foxglove::MessageHeader header{};
  foxglove::TimeFrame time_bytes{};
  Payload payload;                 // text and data
  std::uint64_t key = 0;           // a newer frame of the same key replaces it; 0: never replaced
  SteadyClock::time_point due;     // data: the tick it belongs to
  SteadyClock::time_point queued;  // when it was queued for this client
  std::size_t bytes() const {
    return type == time ? time_bytes.size() : (type == data ? header.size() : 0) + payload->size();
  }
};

constexpr std::uint64_t kTimeKey = ~0ull;

std::uint64_t queue_key(std::uint32_t subscription, std::uint32_t slot) {
  return (static_cast<std::uint64_t>(subscription) << 32) | slot;
}

std::string json_error(const std::string& message) {
  return nlohmann::json{{"error", message}}.dump() + "\n";
}

// whether the comma-separated Sec-WebSocket-Protocol offers ours
bool offers_subprotocol(std::string_view header) {
  while (!header.empty()) {
    const auto comma = header.find(',');
    std::string_view token = header.substr(0, comma);
    while (!token.empty() && (token.front() == ' ' || token.front() == '\t'))
      token.remove_prefix(1);
    while (!token.empty() && (token.back() == ' ' || token.back() == '\t')) token.remove_suffix(1);
    if (token == foxglove::kSubprotocol) return true;
    if (comma == std::string_view::npos) break;
    header.remove_prefix(comma + 1);
  }
  return false;
}

}  // namespace

class FoxgloveServer::Impl {
 public:
  class Client;

  Impl(Service& service, Metrics& metrics, FoxgloveOptions options);
  ~Impl();

  int bind(const std::string& host, int port);
  void start();
  void stop();

  std::size_t client_count() const { return client_count_.load(); }
  std::size_t channel_count() const { return channel_count_.load(); }
  FoxgloveCounters counters() const;
  const FoxgloveOptions& options() const { return options_; }

  // I/O thread ------------------------------------------------------------------------------
  void accept();
  void handshake(tcp::socket socket);
  void reject(std::shared_ptr<beast::tcp_stream> stream, http::status status,
              const std::string& message, unsigned version);
  void admit(std::shared_ptr<Client> client);
  void remove(Client& client);
  void changed();  // a client closed or subscribed: the count and what to predict
  std::size_t open_clients() const;
  void take(Client& client, const std::string& text, bool binary);
  void subscribe(Client& client, const foxglove::Subscribe& s);
  void unsubscribe(Client& client, const foxglove::Unsubscribe& u);
  void robot_appeared(const std::string& robot);
  void robot_evicted(const std::string& robot);
  void deliver(const RobotTick& tick);
  void send_time(double t);
  void check_stalls();
  void update_wants();
  Payload advertisement(const std::vector<foxglove::Channel>& channels) const;
  std::uint32_t add_channel(Kind kind, const std::string& topic, const std::string& schema,
                            const std::string& robot);

  // ticker and prediction threads -----------------------------------------------------------
  void run_ticker();
  void run_predictions();
  void predict(const std::string& robot, Wants wants, SteadyClock::time_point due);

  std::string prometheus() const;

  Service& service_;
  Metrics& metrics_;
  FoxgloveOptions options_;
  asio::io_context io_;
  std::optional<asio::executor_work_guard<asio::io_context::executor_type>> work_;
  tcp::acceptor acceptor_{io_};
  asio::steady_timer stall_timer_{io_};
  std::thread io_thread_;
  std::string session_id_;
  bool stopping_io_ = false;  // I/O thread: no new connection or message

  // on the I/O thread only
  std::map<std::uint32_t, ChannelInfo> channels_;
  std::map<std::string, RobotChannels> robots_;
  std::map<std::uint64_t, std::shared_ptr<Client>> clients_;
  std::uint32_t next_channel_ = 1, next_slot_ = 1;
  std::uint64_t next_client_ = 1;
  std::map<std::string, std::string, std::less<>> schemas_;  // name -> compact text
  std::uint32_t tf_channel_ = 0;
  Payload map_payload_;  // the /map message, made once
  double map_t_ = 0.0;

  // what the ticker predicts, written by the I/O thread
  mutable std::mutex wants_mutex_;
  std::map<std::string, Wants> wants_;

  // the ticker and the prediction threads
  std::mutex jobs_mutex_;
  std::condition_variable jobs_wake_, ticker_wake_;
  struct Job {
    std::string robot;
    Wants wants;
    SteadyClock::time_point due;
  };
  std::deque<Job> jobs_;
  std::set<std::string> busy_;  // robots whose tick is being predicted
  bool stopping_ = false;
  bool started_ = false;
  std::thread ticker_;
  std::vector<std::thread> predictors_;

  // counters, read from any thread
  std::atomic<std::size_t> client_count_{0}, channel_count_{0};
  std::atomic<std::uint64_t> connected_{0}, refused_{0}, rejected_{0}, dropped_stalled_{0},
      dropped_queue_{0}, closed_malformed_{0}, messages_{0}, skipped_{0}, bytes_{0}, ticks_{0},
      ticks_skipped_{0}, errors_{0}, prediction_errors_{0};
  LatencyHistogram send_latency_;  // queued -> written
  LatencyHistogram tick_latency_;  // the message's tick -> written
};

// One WebSocket client, on the I/O thread. Open: it gets messages. Closing: its closing
// handshake is under way (after the write in progress), it gets nothing more. Ended: its socket is
// closed and the server has forgotten it.
class FoxgloveServer::Impl::Client : public std::enable_shared_from_this<Client> {
 public:
  enum class State { open, closing, ended };

  Client(Impl& server, std::uint64_t id, beast::tcp_stream stream)
      : server_(server), id_(id), ws_(std::move(stream)) {}

  std::uint64_t id() const { return id_; }
  websocket::stream<beast::tcp_stream>& ws() { return ws_; }
  bool open() const { return state_ == State::open; }

  // the subscriptions: id -> channel, and channel -> id
  std::map<std::uint32_t, std::uint32_t> subscriptions;
  std::map<std::uint32_t, std::uint32_t> by_channel;
  std::map<std::uint32_t, std::uint64_t> sync_sent;  // subscription -> the generation sent

  void read() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->on_read(ec);
    });
  }

  // queues a frame; one of the same key not yet written is replaced by it
  void send(Outgoing o) {
    if (state_ != State::open) return;
    o.queued = SteadyClock::now();
    if (o.key != 0) {
      if (const auto it = by_key_.find(o.key); it != by_key_.end()) {
        queued_bytes_ -= it->second->bytes();
        queued_bytes_ += o.bytes();
        if (it->second->type == Outgoing::data) server_.skipped_.fetch_add(1);
        *it->second = std::move(o);
        return;
      }
    }
    queued_bytes_ += o.bytes();
    queue_.push_back(std::move(o));
    if (queue_.back().key != 0) by_key_[queue_.back().key] = std::prev(queue_.end());
    if (queued_bytes_ > server_.options_.max_queued_bytes) {
      server_.dropped_queue_.fetch_add(1);
      drop();
      return;
    }
    pump();
  }

  void send_text(Payload text) {
    Outgoing o;
    o.type = Outgoing::text;
    o.payload = std::move(text);
    send(std::move(o));
  }

  // the frames of a subscription not yet written go
  void forget(std::uint32_t subscription) {
    for (auto it = queue_.begin(); it != queue_.end();) {
      if (it->type == Outgoing::data && it->key >> 32 == subscription) {
        queued_bytes_ -= it->bytes();
        by_key_.erase(it->key);
        it = queue_.erase(it);
      } else {
        ++it;
      }
    }
  }

  // whether its write has been waiting longer than `limit`
  bool stalled(SteadyClock::time_point now, SteadyClock::duration limit) const {
    return state_ != State::ended && writing_ && now - write_started_ > limit;
  }

  // the closing handshake with `code` and `reason`, once the write in progress is done
  void close(websocket::close_code code, const std::string& reason) {
    if (state_ != State::open) return;
    state_ = State::closing;
    clear();
    close_reason_ = websocket::close_reason(code, reason);
    server_.changed();
    if (!writing_) start_close();
  }

  // ends the connection at once (a client that does not read, or the server stopping)
  void drop() {
    if (state_ == State::ended) return;
    state_ = State::ended;
    clear();
    server_.remove(*this);
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().shutdown(tcp::socket::shutdown_both, ignored);
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }

 private:
  void clear() {
    queue_.clear();
    by_key_.clear();
    queued_bytes_ = 0;
  }

  void start_close() {
    close_started_ = true;
    // the reads that follow end with the client's answer, or the handshake timeout
    ws_.async_close(close_reason_, [self = shared_from_this()](beast::error_code) {});
  }

  void on_read(beast::error_code ec) {
    if (ec) {
      // a frame too large (1009) or text that is not UTF-8 (1007): the stream has closed it
      if (state_ == State::open &&
          (ec == websocket::error::message_too_big || ec == websocket::error::bad_frame_payload))
        server_.closed_malformed_.fetch_add(1);
      if (state_ != State::ended) {
        state_ = State::ended;
        clear();
        server_.remove(*this);
      }
      return;
    }
    if (state_ == State::open)
      server_.take(*this, beast::buffers_to_string(buffer_.data()), ws_.got_binary());
    buffer_.consume(buffer_.size());
    read();  // until the stream ends (after a close began too: that reads the client's answer)
  }

  void pump() {
    if (writing_ || queue_.empty() || state_ != State::open) return;
    in_flight_ = std::move(queue_.front());
    if (in_flight_->key != 0) by_key_.erase(in_flight_->key);
    queue_.pop_front();
    queued_bytes_ -= in_flight_->bytes();
    writing_ = true;
    write_started_ = SteadyClock::now();
    auto done = [self = shared_from_this()](beast::error_code ec, std::size_t n) {
      self->on_write(ec, n);
    };
    switch (in_flight_->type) {
      case Outgoing::text:
        ws_.text(true);
        ws_.async_write(asio::buffer(*in_flight_->payload), std::move(done));
        break;
      case Outgoing::data: {
        ws_.binary(true);
        const std::array<asio::const_buffer, 2> frame = {asio::buffer(in_flight_->header),
                                                         asio::buffer(*in_flight_->payload)};
        ws_.async_write(frame, std::move(done));
        break;
      }
      case Outgoing::time:
        ws_.binary(true);
        ws_.async_write(asio::buffer(in_flight_->time_bytes), std::move(done));
        break;
    }
  }

  void on_write(beast::error_code ec, std::size_t n) {
    writing_ = false;
    if (ec) {
      in_flight_.reset();
      drop();
      return;
    }
    server_.bytes_.fetch_add(n);
    if (in_flight_->type == Outgoing::data) {
      server_.messages_.fetch_add(1);
      const auto now = SteadyClock::now();
      server_.send_latency_.observe(Seconds(now - in_flight_->queued).count());
      server_.tick_latency_.observe(Seconds(now - in_flight_->due).count());
    }
    in_flight_.reset();
    if (state_ == State::closing && !close_started_) return start_close();
    pump();
  }

  Impl& server_;
  const std::uint64_t id_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::list<Outgoing> queue_;
  std::unordered_map<std::uint64_t, std::list<Outgoing>::iterator> by_key_;
  std::size_t queued_bytes_ = 0;
  std::optional<Outgoing> in_flight_;
  bool writing_ = false;
  SteadyClock::time_point write_started_;
  State state_ = State::open;
  bool close_started_ = false;
  websocket::close_reason close_reason_;
};

FoxgloveServer::Impl::Impl(Service& service, Metrics& metrics, FoxgloveOptions options)
    : service_(service), metrics_(metrics), options_(std::move(options)) {
  if (!(options_.rate > 0.0 && options_.rate <= 30.0))
    throw Error("--foxglove-rate: expected a rate in (0, 30] Hz, got " +
                format_exact(options_.rate));
  if (options_.max_clients == 0) throw Error("--max-foxglove-clients: expected at least 1");
  options_.prediction_threads = std::clamp(options_.prediction_threads, 1, 64);
  session_id_ = format_exact(std::round(service_.now() * 1000.0) / 1000.0);
  // the schemas, compact, and the channels every server has
  for (const auto& schema : foxglove::embedded_schemas())
    schemas_[std::string(schema.name)] = nlohmann::json::parse(schema.text).dump();
  add_channel(Kind::map, "/map", "foxglove.Grid", "");
  tf_channel_ = add_channel(Kind::tf, "/tf", "foxglove.FrameTransforms", "");
  channel_count_ = channels_.size();
  map_t_ = service_.now();
  map_payload_ = std::make_shared<const std::string>(
      foxglove::map_message(service_.world().grid(), map_t_).json);
  metrics_.set_text_metrics("foxglove", [this] { return prometheus(); });
}

FoxgloveServer::Impl::~Impl() {
  stop();
  metrics_.set_text_metrics("foxglove", nullptr);
}

int FoxgloveServer::Impl::bind(const std::string& host, int port) {
  beast::error_code ec;
  const auto address = asio::ip::make_address(host == "localhost" ? "127.0.0.1" : host, ec);
  if (ec) throw Error("--bind: '" + host + "' is not an IP address");
  const tcp::endpoint endpoint(address, static_cast<unsigned short>(port));
  acceptor_.open(endpoint.protocol(), ec);
  if (!ec) acceptor_.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) acceptor_.bind(endpoint, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec)
    throw Error("--foxglove-port: cannot listen on " + host + ":" + std::to_string(port) + ": " +
                ec.message());
  return acceptor_.local_endpoint().port();
}

void FoxgloveServer::Impl::start() {
  if (started_) return;
  started_ = true;
  work_.emplace(io_.get_executor());
  // the robots from now on, and those known already
  service_.set_robot_listener([this](const std::string& robot, RobotEvent event) {
    asio::post(io_, [this, robot, event] {
      if (event == RobotEvent::appeared)
        robot_appeared(robot);
      else
        robot_evicted(robot);
    });
  });
  asio::post(io_, [this] {
    for (const auto& id : service_.robot_ids()) robot_appeared(id);
  });
  accept();
  check_stalls();
  io_thread_ = std::thread([this] { io_.run(); });
  ticker_ = std::thread([this] { run_ticker(); });
  for (int i = 0; i < options_.prediction_threads; ++i)
    predictors_.emplace_back([this] { run_predictions(); });
}

void FoxgloveServer::Impl::stop() {
  if (!started_) return;
  started_ = false;
  service_.set_robot_listener(nullptr);
  {
    const std::lock_guard lock(jobs_mutex_);
    stopping_ = true;
  }
  ticker_wake_.notify_all();
  jobs_wake_.notify_all();
  if (ticker_.joinable()) ticker_.join();
  for (auto& t : predictors_)
    if (t.joinable()) t.join();
  predictors_.clear();
  // every connection ends, then the I/O thread
  asio::post(io_, [this] {
    stopping_io_ = true;
    beast::error_code ignored;
    acceptor_.close(ignored);
    stall_timer_.cancel();
    const auto all = clients_;
    for (const auto& [id, c] : all) c->drop();
    io_.stop();  // connections still in their HTTP handshake are not waited for
  });
  work_.reset();
  if (io_thread_.joinable()) io_thread_.join();
}

FoxgloveCounters FoxgloveServer::Impl::counters() const {
  FoxgloveCounters c;
  c.connected = connected_;
  c.refused = refused_;
  c.rejected = rejected_;
  c.dropped_stalled = dropped_stalled_;
  c.dropped_queue = dropped_queue_;
  c.closed_malformed = closed_malformed_;
  c.messages = messages_;
  c.skipped = skipped_;
  c.bytes = bytes_;
  c.ticks = ticks_;
  c.ticks_skipped = ticks_skipped_;
  c.errors = errors_;
  return c;
}

// ---------------------------------------------------------------------------------------------
// connections

void FoxgloveServer::Impl::accept() {
  acceptor_.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (stopping_io_ || !acceptor_.is_open()) return;
    if (!ec) handshake(std::move(socket));
    accept();
  });
}

void FoxgloveServer::Impl::handshake(tcp::socket socket) {
  beast::error_code ignored;
  socket.set_option(tcp::no_delay(true), ignored);
  socket.set_option(asio::socket_base::send_buffer_size(options_.socket_send_buffer), ignored);
  auto stream = std::make_shared<beast::tcp_stream>(std::move(socket));
  auto buffer = std::make_shared<beast::flat_buffer>();
  auto parser = std::make_shared<http::request_parser<http::empty_body>>();
  parser->header_limit(16 * 1024);
  stream->expires_after(
      std::chrono::duration_cast<SteadyClock::duration>(Seconds(options_.handshake_timeout)));
  http::async_read_header(
      *stream, *buffer, *parser, [this, stream, buffer, parser](beast::error_code ec, std::size_t) {
        if (stopping_io_) return;
        if (ec == beast::error::timeout || ec == http::error::end_of_stream ||
            ec == asio::error::eof || ec == asio::error::connection_reset) {
          rejected_.fetch_add(1);
          return;  // nothing (or not in time): closed without an answer
        }
        if (ec) {
          return reject(
              stream, http::status::bad_request,
              "not an HTTP request (" + ec.message() + "): this is PSS's Foxglove WebSocket port",
              11);
        }
        auto& req = parser->get();
        if (!websocket::is_upgrade(req)) {
          return reject(stream, http::status::upgrade_required,
                        "this is PSS's Foxglove WebSocket port: connect with a Foxglove "
                        "WebSocket client (subprotocol foxglove.websocket.v1); the HTTP API is on "
                        "pss serve --port",
                        req.version());
        }
        const auto offered = req[http::field::sec_websocket_protocol];
        if (!offers_subprotocol(std::string_view(offered.data(), offered.size()))) {
          return reject(stream, http::status::bad_request,
                        "Sec-WebSocket-Protocol: expected foxglove.websocket.v1, got '" +
                            std::string(offered.data(), std::min<std::size_t>(offered.size(), 64)) +
                            "'",
                        req.version());
        }
        // the WebSocket handshake; its own timeouts from here on
        stream->expires_never();
        auto client = std::make_shared<Client>(*this, next_client_++, std::move(*stream));
        auto& ws = client->ws();
        websocket::stream_base::timeout timeout;
        timeout.handshake_timeout =
            std::chrono::duration_cast<SteadyClock::duration>(Seconds(options_.handshake_timeout));
        // a client that answers no ping for this long is gone (it pongs while it reads)
        timeout.idle_timeout = std::chrono::duration_cast<SteadyClock::duration>(
            Seconds(std::max(10.0, 2.0 * options_.stall_timeout)));
        timeout.keep_alive_pings = true;
        ws.set_option(timeout);
        ws.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
          res.set(http::field::sec_websocket_protocol, std::string(foxglove::kSubprotocol));
          res.set(http::field::server, "pss");
        }));
        ws.read_message_max(options_.max_message_bytes);
        ws.auto_fragment(false);
        ws.async_accept(req, [this, client](beast::error_code accept_ec) {
          if (accept_ec || stopping_io_) {
            rejected_.fetch_add(1);
            return;
          }
          admit(client);
        });
      });
}

void FoxgloveServer::Impl::reject(std::shared_ptr<beast::tcp_stream> stream, http::status status,
                                  const std::string& message, unsigned version) {
  rejected_.fetch_add(1);
  auto res = std::make_shared<http::response<http::string_body>>(status, version);
  res->set(http::field::server, "pss");
  res->set(http::field::content_type, "application/json");
  if (status == http::status::upgrade_required) {
    res->set(http::field::upgrade, "websocket");
    res->set(http::field::sec_websocket_protocol, std::string(foxglove::kSubprotocol));
  }
  res->keep_alive(false);
  res->body() = json_error(message);
  res->prepare_payload();
  http::async_write(*stream, *res, [stream, res](beast::error_code, std::size_t) {
    beast::error_code ignored;
    stream->socket().shutdown(tcp::socket::shutdown_send, ignored);
    stream->close();
  });
}

void FoxgloveServer::Impl::admit(std::shared_ptr<Client> client) {
  clients_.emplace(client->id(), client);
  if (open_clients() > options_.max_clients) {
    // the handshake is done, so that the client reads why
    refused_.fetch_add(1);
    client->close(websocket::close_code::try_again_later,
                  "too many Foxglove clients: " + std::to_string(options_.max_clients) +
                      " are connected (--max-foxglove-clients " +
                      std::to_string(options_.max_clients) + "); retry later");
    client->read();
    return;
  }
  connected_.fetch_add(1);
  client_count_ = open_clients();
  client->send_text(std::make_shared<const std::string>(
      foxglove::server_info(options_.name, {"time"}, session_id_)));
  std::vector<foxglove::Channel> all;
  for (const auto& [id, c] : channels_) all.push_back(c.channel);
  client->send_text(advertisement(all));
  client->read();
}

void FoxgloveServer::Impl::remove(Client& client) {
  const auto it = clients_.find(client.id());
  if (it == clients_.end()) return;
  clients_.erase(it);
  changed();
}

void FoxgloveServer::Impl::changed() {
  client_count_ = open_clients();
  update_wants();
}

std::size_t FoxgloveServer::Impl::open_clients() const {
  std::size_t n = 0;
  for (const auto& [id, c] : clients_) n += c->open() ? 1 : 0;
  return n;
}

std::uint32_t FoxgloveServer::Impl::add_channel(Kind kind, const std::string& topic,
                                                const std::string& schema,
                                                const std::string& robot) {
  const auto text = schemas_.find(schema);
  if (text == schemas_.end()) throw Error("no embedded Foxglove schema '" + schema + "'");
  const std::uint32_t id = next_channel_++;
  channels_[id] = {{id, topic, schema, text->second}, kind, robot};
  channel_count_ = channels_.size();
  return id;
}

Payload FoxgloveServer::Impl::advertisement(const std::vector<foxglove::Channel>& channels) const {
  return std::make_shared<const std::string>(foxglove::advertise(channels));
}

// ---------------------------------------------------------------------------------------------
// what clients ask

void FoxgloveServer::Impl::take(Client& client, const std::string& text, bool binary) {
  const foxglove::ClientMessage m =
      binary ? foxglove::parse_binary(text) : foxglove::parse_text(text);
  if (const auto* s = std::get_if<foxglove::Subscribe>(&m)) return subscribe(client, *s);
  if (const auto* u = std::get_if<foxglove::Unsubscribe>(&m)) return unsubscribe(client, *u);
  const auto& refusal = std::get<foxglove::Refusal>(m);
  if (refusal.close) {
    closed_malformed_.fetch_add(1);
    client.close(websocket::close_code::bad_payload, refusal.message.substr(0, 120));
    return;
  }
  errors_.fetch_add(1);
  client.send_text(std::make_shared<const std::string>(
      foxglove::status(foxglove::StatusLevel::error, refusal.message)));
}

void FoxgloveServer::Impl::subscribe(Client& client, const foxglove::Subscribe& s) {
  std::string problems;
  bool added = false;
  for (const auto& [id, channel_id] : s.subscriptions) {
    const auto channel = channels_.find(channel_id);
    std::string problem;
    if (channel == channels_.end())
      problem = "subscribe: no channel " + std::to_string(channel_id);
    else if (client.subscriptions.count(id) != 0)
      problem = "subscribe: subscription id " + std::to_string(id) + " is in use";
    else if (client.by_channel.count(channel_id) != 0)
      problem = "subscribe: channel " + std::to_string(channel_id) + " (" +
                channel->second.channel.topic + ") is subscribed already";
    else if (client.subscriptions.size() >= foxglove::kMaxSubscriptions)
      problem =
          "subscribe: at most " + std::to_string(foxglove::kMaxSubscriptions) + " subscriptions";
    if (!problem.empty()) {
      if (problems.size() < 1000) problems += (problems.empty() ? "" : "; ") + problem;
      continue;
    }
    client.subscriptions[id] = channel_id;
    client.by_channel[channel_id] = id;
    added = true;
    // the map, once per subscription
    if (channel->second.kind == Kind::map) {
      Outgoing o;
      o.type = Outgoing::data;
      o.header = foxglove::message_data_header(id, foxglove::to_nanoseconds(map_t_));
      o.payload = map_payload_;
      o.key = queue_key(id, 0);
      o.due = SteadyClock::now();
      client.send(std::move(o));
    }
  }
  if (!problems.empty()) {
    errors_.fetch_add(1);
    client.send_text(std::make_shared<const std::string>(
        foxglove::status(foxglove::StatusLevel::error, problems)));
  }
  if (added) update_wants();
}

void FoxgloveServer::Impl::unsubscribe(Client& client, const foxglove::Unsubscribe& u) {
  std::string unknown;
  bool removed = false;
  for (const std::uint32_t id : u.subscriptions) {
    const auto it = client.subscriptions.find(id);
    if (it == client.subscriptions.end()) {
      if (unknown.size() < 200) unknown += (unknown.empty() ? "" : ", ") + std::to_string(id);
      continue;
    }
    client.by_channel.erase(it->second);
    client.sync_sent.erase(id);
    client.subscriptions.erase(it);
    client.forget(id);
    removed = true;
  }
  if (!unknown.empty()) {
    client.send_text(std::make_shared<const std::string>(foxglove::status(
        foxglove::StatusLevel::warning, "unsubscribe: no subscription " + unknown)));
  }
  if (removed) update_wants();
}

void FoxgloveServer::Impl::update_wants() {
  std::map<std::string, Wants> wants;
  bool tf = false;
  for (const auto& [id, client] : clients_) {
    if (!client->open()) continue;
    for (const auto& [sub, channel_id] : client->subscriptions) {
      const auto it = channels_.find(channel_id);
      if (it == channels_.end()) continue;
      const ChannelInfo& c = it->second;
      if (c.kind == Kind::tf) tf = true;
      if (c.kind == Kind::pose) wants[c.robot].pose = true;
      if (c.kind == Kind::scene) wants[c.robot].scene = true;
      if (c.kind == Kind::sync) wants[c.robot].sync = true;
    }
  }
  if (tf)
    for (const auto& [robot, channels] : robots_) wants[robot].tf = true;
  const std::lock_guard lock(wants_mutex_);
  wants_ = std::move(wants);
}

// ---------------------------------------------------------------------------------------------
// robots and their messages

void FoxgloveServer::Impl::robot_appeared(const std::string& robot) {
  if (stopping_io_ || robots_.count(robot) != 0) return;
  RobotChannels r;
  r.slot = next_slot_++;
  r.pose = add_channel(Kind::pose, "/pss/" + robot + "/pose", "foxglove.PoseInFrame", robot);
  r.scene = add_channel(Kind::scene, "/pss/" + robot + "/scene", "foxglove.SceneUpdate", robot);
  r.sync = add_channel(Kind::sync, "/pss/" + robot + "/sync", "pss.SyncMessage", robot);
  robots_[robot] = r;
  const Payload text = advertisement(
      {channels_[r.pose].channel, channels_[r.scene].channel, channels_[r.sync].channel});
  for (const auto& [id, c] : clients_) c->send_text(text);
  update_wants();  // /tf's subscribers want it too
}

void FoxgloveServer::Impl::robot_evicted(const std::string& robot) {
  const auto it = robots_.find(robot);
  if (stopping_io_ || it == robots_.end()) return;
  const std::vector<std::uint32_t> ids = {it->second.pose, it->second.scene, it->second.sync};
  robots_.erase(it);
  for (const std::uint32_t id : ids) channels_.erase(id);
  channel_count_ = channels_.size();
  const Payload text = std::make_shared<const std::string>(foxglove::unadvertise(ids));
  for (const auto& [cid, c] : clients_) {
    for (const std::uint32_t id : ids) {
      const auto sub = c->by_channel.find(id);
      if (sub == c->by_channel.end()) continue;
      c->forget(sub->second);
      c->sync_sent.erase(sub->second);
      c->subscriptions.erase(sub->second);
      c->by_channel.erase(sub);
    }
    c->send_text(text);
  }
  update_wants();
}

void FoxgloveServer::Impl::deliver(const RobotTick& tick) {
  const auto robot = robots_.find(tick.robot);
  if (stopping_io_ || robot == robots_.end()) return;
  const RobotChannels& r = robot->second;
  const std::uint64_t stamp = foxglove::to_nanoseconds(tick.t);
  const auto data = [&](std::uint32_t sub, const Payload& payload) {
    Outgoing o;
    o.type = Outgoing::data;
    o.header = foxglove::message_data_header(sub, stamp);
    o.payload = payload;
    o.key = queue_key(sub, r.slot);
    o.due = tick.due;
    return o;
  };
  const auto all = clients_;  // a client dropped while sending leaves the map
  for (const auto& [id, c] : all) {
    if (!c->open()) continue;
    const auto sub_of = [&](std::uint32_t channel) -> std::optional<std::uint32_t> {
      const auto it = c->by_channel.find(channel);
      if (it == c->by_channel.end()) return std::nullopt;
      return it->second;
    };
    if (const auto s = sub_of(tf_channel_); s && tick.tf) c->send(data(*s, tick.tf));
    if (const auto s = sub_of(r.pose); s && tick.pose) c->send(data(*s, tick.pose));
    if (const auto s = sub_of(r.scene); s && tick.scene) c->send(data(*s, tick.scene));
    if (const auto s = sub_of(r.sync); s && tick.sync) {
      const auto sent = c->sync_sent.find(*s);
      if (sent == c->sync_sent.end() || sent->second != tick.generation) {
        c->sync_sent[*s] = tick.generation;
        c->send(data(*s, tick.sync));
      }
    }
  }
}

void FoxgloveServer::Impl::send_time(double t) {
  if (stopping_io_) return;
  const auto frame = foxglove::time_frame(foxglove::to_nanoseconds(t));
  const auto all = clients_;
  for (const auto& [id, c] : all) {
    Outgoing o;
    o.type = Outgoing::time;
    o.time_bytes = frame;
    o.key = kTimeKey;
    c->send(std::move(o));
  }
}

void FoxgloveServer::Impl::check_stalls() {
  if (stopping_io_) return;
  const auto now = SteadyClock::now();
  const auto limit =
      std::chrono::duration_cast<SteadyClock::duration>(Seconds(options_.stall_timeout));
  std::vector<std::shared_ptr<Client>> stalled;
  for (const auto& [id, c] : clients_)
    if (c->stalled(now, limit)) stalled.push_back(c);
  for (const auto& c : stalled) {
    dropped_stalled_.fetch_add(1);
    c->drop();
  }
  stall_timer_.expires_after(std::chrono::milliseconds(100));
  stall_timer_.async_wait([this](beast::error_code ec) {
    if (!ec) check_stalls();
  });
}

// ---------------------------------------------------------------------------------------------
// ticks and predictions

void FoxgloveServer::Impl::run_ticker() {
  const auto period =
      std::chrono::duration_cast<SteadyClock::duration>(Seconds(1.0 / options_.rate));
  // ticks on a grid of the steady clock
  auto next =
      SteadyClock::time_point((SteadyClock::now().time_since_epoch() / period + 1) * period);
  std::unique_lock lock(jobs_mutex_);
  for (;;) {
    if (ticker_wake_.wait_until(lock, next, [this] { return stopping_; })) return;
    const auto due = next;
    next += period;
    if (const auto now = SteadyClock::now(); now >= next)
      next = due + ((now - due) / period + 1) * period;  // late: the missed ticks are skipped
    std::map<std::string, Wants> wants;
    {
      const std::lock_guard w(wants_mutex_);
      wants = wants_;
    }
    const double t = service_.now();
    asio::post(io_, [this, t] { send_time(t); });
    for (const auto& [robot, want] : wants) {
      if (busy_.count(robot) != 0) {
        ticks_skipped_.fetch_add(1);
        continue;
      }
      busy_.insert(robot);
      jobs_.push_back({robot, want, due});
    }
    jobs_wake_.notify_all();
  }
}

void FoxgloveServer::Impl::run_predictions() {
  std::unique_lock lock(jobs_mutex_);
  for (;;) {
    jobs_wake_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
    if (stopping_) return;
    Job job = std::move(jobs_.front());
    jobs_.pop_front();
    lock.unlock();
    predict(job.robot, job.wants, job.due);
    lock.lock();
    busy_.erase(job.robot);
  }
}

void FoxgloveServer::Impl::predict(const std::string& robot, Wants wants,
                                   SteadyClock::time_point due) {
  RobotTick tick;
  tick.robot = robot;
  tick.due = due;
  try {
    const Prediction p = service_.predict(robot, std::nullopt, true, wants.tf, 0.0, wants.scene);
    ticks_.fetch_add(1);
    tick.t = p.t;
    tick.generation = p.generation;
    const Pose2& pose = p.pss->pose;
    if (wants.tf) {
      std::optional<Pose2> ghost;
      if (p.extrapolation) ghost = p.extrapolation->pose;
      tick.tf = std::make_shared<const std::string>(
          foxglove::transforms_message(robot, p.t, pose, ghost));
    }
    if (wants.pose)
      tick.pose = std::make_shared<const std::string>(foxglove::pose_message(p.t, pose));
    if (wants.scene) {
      foxglove::SceneInput in;
      in.robot = robot;
      in.t = p.t;
      in.pose = pose;
      in.radius = service_.world().robot().radius;
      in.height = service_.world().robot().height;
      in.goal = p.sync.goal;
      in.spread = p.pss->spread;
      in.plan = plan_of(p.sync);
      // where PSS drives it: its planner's path from the predicted pose to the goal
      if (p.sync.goal) {
        const Eigen::Vector2d from(pose.x, pose.y);
        try {
          const auto& planner = service_.planner();
          const auto vf = planner.value_function(*p.sync.goal, from);
          in.predicted_path = planner.plan(*vf, from, *p.sync.goal).path;
        } catch (const Error&) {
          // a goal the planner cannot take has no path to draw
        }
      }
      tick.scene = std::make_shared<const std::string>(foxglove::scene_message(in));
    }
    if (wants.sync) tick.sync = std::make_shared<const std::string>(to_json(p.sync).dump());
  } catch (const std::exception&) {
    // the robot is gone (its removal is on its way) or cannot be predicted now: no messages
    prediction_errors_.fetch_add(1);
    return;
  }
  asio::post(io_, [this, tick = std::move(tick)] { deliver(tick); });
}

std::string FoxgloveServer::Impl::prometheus() const {
  std::string out;
  const auto counter = [&](const char* name, const char* help, std::uint64_t v,
                           const char* labels = "") {
    out += std::string("# HELP ") + name + " " + help + "\n# TYPE " + name + " counter\n";
    out += std::string(name) + labels + " " + std::to_string(v) + "\n";
  };
  out +=
      "# HELP pss_foxglove_clients Foxglove WebSocket clients connected.\n"
      "# TYPE pss_foxglove_clients gauge\n"
      "pss_foxglove_clients " +
      std::to_string(client_count_.load()) + "\n";
  out +=
      "# HELP pss_foxglove_channels Foxglove channels advertised.\n"
      "# TYPE pss_foxglove_channels gauge\n"
      "pss_foxglove_channels " +
      std::to_string(channel_count_.load()) + "\n";
  counter("pss_foxglove_clients_connected_total", "Foxglove clients accepted.", connected_);
  counter("pss_foxglove_clients_refused_total",
          "Foxglove clients refused beyond --max-foxglove-clients.", refused_);
  counter("pss_foxglove_requests_rejected_total",
          "Requests to the Foxglove port that were no Foxglove WebSocket upgrade.", rejected_);
  out +=
      "# HELP pss_foxglove_clients_dropped_total Foxglove clients dropped, by reason.\n"
      "# TYPE pss_foxglove_clients_dropped_total counter\n";
  out += "pss_foxglove_clients_dropped_total{reason=\"stalled\"} " +
         std::to_string(dropped_stalled_.load()) + "\n";
  out += "pss_foxglove_clients_dropped_total{reason=\"queue\"} " +
         std::to_string(dropped_queue_.load()) + "\n";
  out += "pss_foxglove_clients_dropped_total{reason=\"malformed\"} " +
         std::to_string(closed_malformed_.load()) + "\n";
  counter("pss_foxglove_messages_total", "Foxglove message data frames sent.", messages_);
  counter("pss_foxglove_messages_skipped_total",
          "Foxglove messages replaced by a newer one before their client read them.", skipped_);
  counter("pss_foxglove_bytes_total", "Bytes of Foxglove frames sent.", bytes_);
  counter("pss_foxglove_ticks_total", "Robot ticks predicted for Foxglove clients.", ticks_);
  counter("pss_foxglove_ticks_skipped_total",
          "Robot ticks skipped: the robot's previous tick was still predicting.", ticks_skipped_);
  counter("pss_foxglove_prediction_errors_total",
          "Robot ticks that could not be predicted (the robot gone meanwhile).",
          prediction_errors_);
  counter("pss_foxglove_status_errors_total", "Error status messages sent to Foxglove clients.",
          errors_);
  out +=
      "# HELP pss_foxglove_send_seconds From a message queued for a client until its frame is "
      "written.\n# TYPE pss_foxglove_send_seconds histogram\n";
  send_latency_.write(out, "pss_foxglove_send_seconds");
  out +=
      "# HELP pss_foxglove_tick_seconds From a message's tick (predicting it included) until "
      "its frame is written.\n# TYPE pss_foxglove_tick_seconds histogram\n";
  tick_latency_.write(out, "pss_foxglove_tick_seconds");
  return out;
}

// ---------------------------------------------------------------------------------------------

FoxgloveServer::FoxgloveServer(Service& service, Metrics& metrics, FoxgloveOptions options)
    : impl_(std::make_unique<Impl>(service, metrics, std::move(options))) {}

FoxgloveServer::~FoxgloveServer() = default;

int FoxgloveServer::bind(const std::string& host, int port) {
  return impl_->bind(host, port);
}

void FoxgloveServer::start() {
  impl_->start();
}

void FoxgloveServer::stop() {
  impl_->stop();
}

std::size_t FoxgloveServer::clients() const {
  return impl_->client_count();
}

std::size_t FoxgloveServer::channels() const {
  return impl_->channel_count();
}

FoxgloveCounters FoxgloveServer::counters() const {
  return impl_->counters();
}

const FoxgloveOptions& FoxgloveServer::options() const {
  return impl_->options();
}

}  // namespace pss
