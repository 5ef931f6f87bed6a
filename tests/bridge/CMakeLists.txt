# the bridges: translation and delivery in-process, then each bridge end to end with the broker
# or ROS master, `pss serve` and the bridge as processes
pss_add_test(bridge_tests
  SOURCES
    sync_sender_test.cpp
    vda5050_state_test.cpp
  LIBS pss::bridge nlohmann_json::nlohmann_json
)

pss_add_test(bridge_cli_tests
  SOURCES
    vda5050_bridge_test.cpp
  LIBS pss::predictor PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
)
target_compile_definitions(bridge_cli_tests PRIVATE PSS_BINARY="$<TARGET_FILE:pss>")
add_dependencies(bridge_cli_tests pss)
