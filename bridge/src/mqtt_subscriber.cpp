#include "pss/bridge/mqtt_subscriber.hpp"

#include <mosquitto.h>

#include <atomic>
#include <charconv>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <random>
#include <thread>

#include "pss/predictor/types.hpp"

namespace pss::bridge {

MqttUrl parse_mqtt_url(std::string_view url) {
  const std::string what = "--mqtt " + std::string(url);
  constexpr std::string_view kScheme = "mqtt://";
  if (url.rfind(kScheme, 0) != 0) throw Error(what + ": expected mqtt://HOST[:PORT]");
  std::string_view rest = url.substr(kScheme.size());
  while (!rest.empty() && rest.back() == '/') rest.remove_suffix(1);
  if (rest.find('/') != std::string_view::npos)
    throw Error(what + ": no path expected (the topics are given with --topic)");
  MqttUrl out;
  if (const std::size_t at = rest.rfind('@'); at != std::string_view::npos) {
    const std::string_view credentials = rest.substr(0, at);
    const std::size_t colon = credentials.find(':');
    out.user = std::string(credentials.substr(0, colon));
    if (colon != std::string_view::npos) out.password = std::string(credentials.substr(colon + 1));
    rest.remove_prefix(at + 1);
  }
  const std::size_t colon = rest.rfind(':');
  out.host = std::string(rest.substr(0, colon));
  if (colon != std::string_view::npos) {
    const std::string_view port = rest.substr(colon + 1);
    const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), out.port);
    if (ec != std::errc() || end != port.data() + port.size() || out.port < 1 || out.port > 65535)
      throw Error(what + ": port '" + std::string(port) + "' is not a number in 1..65535");
  }
  if (out.host.empty()) throw Error(what + ": no host");
  return out;
}

std::string mqtt_client_id() {
  std::random_device random;
  std::uniform_int_distribution<int> digit(0, 15);
  std::string id = "pssbridge";
  for (int i = 0; i < 12; ++i) id += "0123456789abcdef"[digit(random)];
  return id;
}

struct MqttSubscriber::Impl {
  Impl(MqttUrl b, std::vector<std::string> t, OnMessage f, BridgeLog& l)
      : broker(std::move(b)), topics(std::move(t)), on_message(std::move(f)), log(l) {}

  MqttUrl broker;
  std::vector<std::string> topics;
  OnMessage on_message;
  BridgeLog& log;
  mosquitto* client = nullptr;
  std::thread thread;
  std::atomic<bool> stop{false};
  std::atomic<bool> is_connected{false};
  std::atomic<int> connects{0};
  int last_subscription = 0;  // message id of the last subscription sent (network thread only)
  std::mutex mutex;
  std::condition_variable wake;

  static constexpr int kKeepAlive = 30;     // s
  static constexpr double kRetryMin = 1.0;  // s
  static constexpr double kRetryMax = 30.0;

  // the network thread: connect (trying again with a backoff), then the library's loop, which
  // reconnects by itself until we disconnect
  void run() {
    double retry = kRetryMin;
    bool said = false;
    while (!stop) {
      const int rc = mosquitto_connect(client, broker.host.c_str(), broker.port, kKeepAlive);
      if (rc == MOSQ_ERR_SUCCESS) break;
      const std::string why = rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc);
      if (!said) log.line("broker " + address() + " not reachable (" + why + "); trying again");
      said = true;
      std::unique_lock lock(mutex);
      wake.wait_for(lock, std::chrono::duration<double>(retry), [&] { return stop.load(); });
      retry = std::min(kRetryMax, retry * 2.0);
    }
    if (stop) return;
    mosquitto_loop_forever(client, 1000, 1);
  }

  std::string address() const { return broker.host + ":" + std::to_string(broker.port); }

  static void connected_cb(mosquitto* m, void* self, int rc) {
    auto& s = *static_cast<Impl*>(self);
    if (rc != 0) {
      s.log.line("broker " + s.address() +
                 " refused the connection: " + mosquitto_connack_string(rc));
      return;
    }
    for (const auto& t : s.topics) mosquitto_subscribe(m, &s.last_subscription, t.c_str(), 0);
  }
  // connected counts from the broker's acknowledgement of the last subscription
  static void subscribed_cb(mosquitto*, void* self, int mid, int, const int*) {
    auto& s = *static_cast<Impl*>(self);
    if (mid != s.last_subscription) return;
    const int n = ++s.connects;
    s.is_connected = true;
    std::string list;
    for (const auto& t : s.topics) list += (list.empty() ? "" : ", ") + t;
    s.log.line((n == 1 ? "connected to broker " : "reconnected to broker ") + s.address() +
               ", subscribed to " + list);
  }
  static void disconnected_cb(mosquitto*, void* self, int rc) {
    auto& s = *static_cast<Impl*>(self);
    s.is_connected = false;
    if (rc != 0 && !s.stop)
      s.log.line("lost the broker " + s.address() + "; reconnecting with backoff");
  }
  static void message_cb(mosquitto*, void* self, const mosquitto_message* m) {
    auto& s = *static_cast<Impl*>(self);
    s.on_message(m->topic, std::string_view(static_cast<const char*>(m->payload),
                                            static_cast<std::size_t>(std::max(0, m->payloadlen))));
  }
};

MqttSubscriber::MqttSubscriber(MqttUrl broker, std::vector<std::string> topics,
                               OnMessage on_message, BridgeLog& log)
    : impl_(std::make_unique<Impl>(std::move(broker), std::move(topics), std::move(on_message),
                                   log)) {
  static std::once_flag init;
  std::call_once(init, [] { mosquitto_lib_init(); });
  Impl& s = *impl_;
  for (const auto& t : s.topics)
    if (mosquitto_sub_topic_check(t.c_str()) != MOSQ_ERR_SUCCESS)
      throw Error("--topic " + t + ": not a valid MQTT subscription");
  s.client = mosquitto_new(mqtt_client_id().c_str(), true, &s);
  if (s.client == nullptr) throw Error("cannot make an MQTT client (out of memory?)");
  if (!s.broker.user.empty())
    mosquitto_username_pw_set(s.client, s.broker.user.c_str(),
                              s.broker.password.empty() ? nullptr : s.broker.password.c_str());
  mosquitto_int_option(s.client, MOSQ_OPT_TCP_NODELAY, 1);
  mosquitto_reconnect_delay_set(s.client, static_cast<unsigned>(Impl::kRetryMin),
                                static_cast<unsigned>(Impl::kRetryMax), true);
  mosquitto_connect_callback_set(s.client, &Impl::connected_cb);
  mosquitto_subscribe_callback_set(s.client, &Impl::subscribed_cb);
  mosquitto_disconnect_callback_set(s.client, &Impl::disconnected_cb);
  mosquitto_message_callback_set(s.client, &Impl::message_cb);
  s.thread = std::thread([&s] { s.run(); });
}

MqttSubscriber::~MqttSubscriber() {
  Impl& s = *impl_;
  {
    const std::lock_guard lock(s.mutex);
    s.stop = true;
  }
  s.wake.notify_all();
  mosquitto_disconnect(s.client);
  s.thread.join();
  mosquitto_destroy(s.client);
}

bool MqttSubscriber::connected() const {
  return impl_->is_connected;
}
int MqttSubscriber::connects() const {
  return impl_->connects;
}

}  // namespace pss::bridge
