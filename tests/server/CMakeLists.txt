# tests of the pss executable's command line (run as a user would) and of the service
pss_add_test(cli_tests
  SOURCES
    cli_test.cpp
    experiment_cli_test.cpp
    plan_cli_test.cpp
    predict_cli_test.cpp
    render_cli_test.cpp
    frames_cli_test.cpp
    import_cli_test.cpp
  LIBS pss_cli nlohmann_json::nlohmann_json
)
target_compile_definitions(cli_tests PRIVATE PSS_BINARY="$<TARGET_FILE:pss>"
                           PSS_SCALE_SCRIPT="${PROJECT_SOURCE_DIR}/scripts/scale_carmen_log.sh")
add_dependencies(cli_tests pss)

# the HTTP service on loopback, in-process (and `pss predict` as the reference for its states);
# with the MJPEG parser its stream tests and the stream load tool read the streams with
pss_add_test(server_tests
  SOURCES
    server_http_test.cpp
    server_browser_test.cpp
    server_render_test.cpp
    server_stream_test.cpp
    ../load/mjpeg_parser_test.cpp
    stream_hub_test.cpp
    sync_bus_test.cpp
    sync_store_test.cpp
  LIBS pss_server nlohmann_json::nlohmann_json PkgConfig::NATS
)
target_compile_definitions(server_tests PRIVATE PSS_BINARY="$<TARGET_FILE:pss>"
                                                 PSS_BROWSER_DIR="${PROJECT_SOURCE_DIR}/tests/browser"
                           PSS_CLUSTER_SCRIPT="${PROJECT_SOURCE_DIR}/deploy/local-cluster.sh")
add_dependencies(server_tests pss)

# the HTTP request framer alone, and cpp-httplib reading what it frames
pss_add_test(http_framer_tests
  SOURCES
    http_framer_test.cpp
  LIBS pss::http_framer PkgConfig::HTTPLIB
)

# the service under hostile and heavy use: latencies, slow clients, limits, crashes (run alone)
pss_add_test(server_limits_tests SERIAL
  SOURCES
    server_isolation_test.cpp
    server_limits_test.cpp
  LIBS pss_server nlohmann_json::nlohmann_json
)
target_compile_definitions(server_limits_tests PRIVATE PSS_BINARY="$<TARGET_FILE:pss>")
add_dependencies(server_limits_tests pss)

# many machines: deploy/local-cluster.sh (nats-server, replicas, nginx) as a user runs it, a
# replica killed and restarted, the stream stopped and back, memory with 1000 robots (run alone)
pss_add_test(server_cluster_tests SERIAL
  SOURCES
    server_cluster_test.cpp
  LIBS pss_server nlohmann_json::nlohmann_json Boost::headers
)
target_compile_definitions(server_cluster_tests PRIVATE PSS_BINARY="$<TARGET_FILE:pss>"
                           PSS_CLUSTER_SCRIPT="${PROJECT_SOURCE_DIR}/deploy/local-cluster.sh")
add_dependencies(server_cluster_tests pss)

# the service's load test against a running `pss serve` (a tool with a report, not a test)
add_executable(pss_load ${CMAKE_CURRENT_SOURCE_DIR}/../load/server_load.cpp)
target_link_libraries(pss_load PRIVATE pss::predictor PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
                                       Threads::Threads pss_options)

# the streams' benchmark command: N MJPEG viewers of a running `pss serve`, frames on time
add_executable(pss_stream_load ${CMAKE_CURRENT_SOURCE_DIR}/../load/stream_load.cpp)
target_include_directories(pss_stream_load PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(pss_stream_load PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
                                              Threads::Threads pss_options)

# the VDA 5050 bridge's benchmark command: a fleet's state messages through a broker and a running
# `pss bridge vda5050 --trace`, publish -> sync-accepted latencies
add_executable(pss_vda5050_load ${CMAKE_CURRENT_SOURCE_DIR}/../load/vda5050_load.cpp)
target_link_libraries(pss_vda5050_load PRIVATE PkgConfig::MOSQUITTO nlohmann_json::nlohmann_json
                                               pss_options)

# the JetStream publish latency of syncs, through the SyncBus as `pss serve --nats` publishes them
add_executable(pss_nats_load ${CMAKE_CURRENT_SOURCE_DIR}/../load/nats_publish_load.cpp)
target_link_libraries(pss_nats_load PRIVATE pss::service nlohmann_json::nlohmann_json
                                            Threads::Threads pss_options)

# the Foxglove WebSocket server: its protocol's bytes, its messages, and the server in-process
# driven by a Beast client (bad input, limits, a client that stops reading)
pss_add_test(foxglove_tests
  SOURCES
    foxglove_protocol_test.cpp
    foxglove_messages_test.cpp
    foxglove_server_test.cpp
  LIBS pss_server pss::foxglove_protocol Boost::headers nlohmann_json::nlohmann_json
)

# the official client: @foxglove/ws-protocol's FoxgloveClient (node, tests/foxglove/client_test.mjs;
# scripts/setup.sh installs it into the build tree) against the server in-process, and the layout
# file samples/foxglove/pss.json against what it advertises (run alone: it counts message rates)
pss_add_test(foxglove_client_tests SERIAL
  SOURCES
    foxglove_client_test.cpp
  LIBS pss_server nlohmann_json::nlohmann_json
)
target_compile_definitions(foxglove_client_tests PRIVATE
  PSS_FOXGLOVE_CLIENT_DIR="${CMAKE_BINARY_DIR}/foxglove-client"
  PSS_FOXGLOVE_TEST_DIR="${PROJECT_SOURCE_DIR}/tests/foxglove"
  PSS_SAMPLES_DIR="${PROJECT_SOURCE_DIR}/samples")

# the Foxglove server's benchmark command: robots posting, N Foxglove clients of a running
# `pss serve --foxglove-port`, messages on time, send latency, the server's CPU
add_executable(pss_foxglove_load ${CMAKE_CURRENT_SOURCE_DIR}/../load/foxglove_load.cpp)
target_link_libraries(pss_foxglove_load PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
                                                Boost::headers Threads::Threads pss_options)
