// An MQTT subscription (libmosquitto) that stays: it connects to the broker, subscribes to its
// topics (wildcards allowed) and hands each message to a callback on its network thread; when
// the broker is not there or goes away it tries again with a backoff (1 s doubling to 30 s) and
// subscribes again, saying so on the bridge's log.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "pss/bridge/bridge_log.hpp"

namespace pss::bridge {

// mqtt://[USER[:PASSWORD]@]HOST[:PORT] (port 1883 when absent); throws pss::Error
struct MqttUrl {
  std::string host;
  int port = 1883;
  std::string user, password;
};
MqttUrl parse_mqtt_url(std::string_view url);

// the MQTT client id of a bridge: `pssbridge` and 12 random hex digits (21 characters of
// [0-9a-z], within what MQTT 3.1.1 says every broker must take: 1 to 23 of [0-9a-zA-Z]),
// different for every bridge. Not the process id: bridges in containers all run as pid 1, and a
// broker closes the older of two connections with one id, so two of them would take turns
// throwing each other off.
std::string mqtt_client_id();

class MqttSubscriber {
 public:
  using OnMessage = std::function<void(std::string_view topic, std::string_view payload)>;

  // starts connecting at once (in the background); throws pss::Error when the client cannot be
  // made at all
  MqttSubscriber(MqttUrl broker, std::vector<std::string> topics, OnMessage on_message,
                 BridgeLog& log);
  ~MqttSubscriber();  // disconnects and stops the network thread
  MqttSubscriber(const MqttSubscriber&) = delete;
  MqttSubscriber& operator=(const MqttSubscriber&) = delete;

  bool connected() const;
  int connects() const;  // successful connections so far (1 + reconnections)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pss::bridge
