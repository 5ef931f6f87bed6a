// The MQTT side of `pss bridge vda5050` without a broker: the client id each bridge gives it.
#include "pss/bridge/mqtt_subscriber.hpp"

#include <cctype>
#include <set>

#include "gtest/gtest.h"

namespace pss::bridge {
namespace {

TEST(MqttSubscriber, EveryBridgeHasAClientIdOfItsOwn) {
  // not the process id: bridges in containers are all pid 1, and the broker closes the older of
  // two connections with one id, so they would throw each other off in turn
  std::set<std::string> ids;
  for (int i = 0; i < 100; ++i) {
    const std::string id = mqtt_client_id();
    EXPECT_EQ(id.rfind("pssbridge", 0), 0u) << id;
    // what MQTT 3.1.1 says every broker must take: 1 to 23 characters of [0-9a-zA-Z]
    EXPECT_LE(id.size(), 23u) << id;
    for (char c : id) EXPECT_TRUE(std::isalnum(static_cast<unsigned char>(c))) << id;
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), 100u);
}

}  // namespace
}  // namespace pss::bridge
