# the bridges: live robots into a PSS server (clients of its sync intake; no GL, no serving)
# pss_bridge: VDA 5050 state translation, sync delivery over HTTP/UDP (no MQTT, no ROS)
add_library(pss_bridge STATIC
  src/bridge_log.cpp
  src/ros_sync.cpp
  src/sync_sender.cpp
  src/vda5050_bridge.cpp
  src/vda5050_state.cpp
)
add_library(pss::bridge ALIAS pss_bridge)
target_include_directories(pss_bridge PUBLIC include PRIVATE src)
target_link_libraries(pss_bridge PUBLIC pss::predictor PkgConfig::HTTPLIB Threads::Threads
                                        pss_options)

# pss_bridge_mqtt: the MQTT subscription (libmosquitto)
add_library(pss_bridge_mqtt STATIC src/mqtt_subscriber.cpp)
add_library(pss::bridge_mqtt ALIAS pss_bridge_mqtt)
target_include_directories(pss_bridge_mqtt PUBLIC include PRIVATE src)
target_link_libraries(pss_bridge_mqtt PUBLIC pss::predictor Threads::Threads pss_options
                                      PRIVATE PkgConfig::MOSQUITTO)

# pss_bridge_ros: the ROS 1 node and the rosbag reader. C++17: ROS 1's message headers use
# std::allocator<void>::rebind, which C++20 removed; so its headers include nothing of C++20
add_library(pss_bridge_ros STATIC src/ros_node.cpp src/rosbag_reader.cpp)
add_library(pss::bridge_ros ALIAS pss_bridge_ros)
set_target_properties(pss_bridge_ros PROPERTIES CXX_STANDARD 17)
target_include_directories(pss_bridge_ros PUBLIC include PRIVATE src)
target_link_libraries(pss_bridge_ros PUBLIC nlohmann_json::nlohmann_json Threads::Threads
                                            pss_options PRIVATE pss_ros1 pss_bridge)
