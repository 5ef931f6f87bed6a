# the bridges: translation and delivery in-process, then each bridge end to end with the broker
# or ROS master, `pss serve` and the bridge as processes
pss_add_test(bridge_tests
  SOURCES
    mqtt_subscriber_test.cpp
    ros_sync_test.cpp
    sync_sender_test.cpp
    vda5050_state_test.cpp
  LIBS pss::bridge pss::bridge_mqtt nlohmann_json::nlohmann_json
)
target_compile_definitions(bridge_tests PRIVATE PSS_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples"
                                                PSS_BINARY="$<TARGET_FILE:pss>")

pss_add_test(bridge_cli_tests
  SOURCES
    ros_package_test.cpp
    vda5050_bridge_test.cpp
  LIBS pss::predictor PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
)
target_compile_definitions(bridge_cli_tests PRIVATE PSS_BINARY="$<TARGET_FILE:pss>"
                                                    PSS_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
add_dependencies(bridge_cli_tests pss)

# ROS 1: the bridge (the test publishes as a ROS node of its own) and bags (written by the test);
# C++17, like ROS 1's message headers
pss_add_test(ros_tests
  SOURCES
    ros_bridge_test.cpp
    rosbag_reader_test.cpp
  LIBS pss::bridge_ros pss_ros1 PkgConfig::HTTPLIB nlohmann_json::nlohmann_json Threads::Threads
)
set_target_properties(ros_tests PROPERTIES CXX_STANDARD 17)
target_compile_definitions(ros_tests PRIVATE PSS_BINARY="$<TARGET_FILE:pss>"
                                             PSS_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")
add_dependencies(ros_tests pss)
