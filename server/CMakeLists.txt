# pss_server: HTTP (cpp-httplib on our own connections), render pool, embedded viewer
set(pss_web_files ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.js
                  ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer.css)
set(pss_web_cpp ${CMAKE_CURRENT_BINARY_DIR}/viewer_assets.cpp)
add_custom_command(
  OUTPUT ${pss_web_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${pss_web_cpp} "-DFILES=${pss_web_files}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/web/embed_web.cmake
  DEPENDS ${pss_web_files} ${CMAKE_CURRENT_SOURCE_DIR}/web/embed_web.cmake
  COMMENT "Embedding the browser viewer"
  VERBATIM)
# pss_service: robot sessions, sync logs, the sync bus (NATS JetStream), query parameters,
# metrics, UDP intake (no GL, no HTTP)
add_library(pss_service STATIC
  src/metrics.cpp
  src/query.cpp
  src/service.cpp
  src/sync_bus.cpp
  src/sync_store.cpp
  src/udp_intake.cpp
)
add_library(pss::service ALIAS pss_service)
target_include_directories(pss_service PUBLIC include PRIVATE src)
target_link_libraries(pss_service PUBLIC pss::predictor Threads::Threads pss_options
                                   PRIVATE PkgConfig::NATS)

# where one HTTP request ends in a connection's bytes: no dependencies, so that its tests and its
# fuzz target build it alone
add_library(pss_http_framer STATIC src/http_framer.cpp)
add_library(pss::http_framer ALIAS pss_http_framer)
target_include_directories(pss_http_framer PUBLIC include)
target_link_libraries(pss_http_framer PRIVATE pss_options)

# the Foxglove WebSocket protocol's bytes (serverInfo, advertise, frames, what clients send):
# nlohmann-json only, so that its tests and its fuzz target build it alone
add_library(pss_foxglove_protocol STATIC src/foxglove_protocol.cpp)
add_library(pss::foxglove_protocol ALIAS pss_foxglove_protocol)
target_include_directories(pss_foxglove_protocol PUBLIC include)
target_link_libraries(pss_foxglove_protocol PUBLIC nlohmann_json::nlohmann_json PRIVATE pss_options)

# the Foxglove channels' JSON schemas (foxglove/schemas), embedded like the viewer
file(GLOB pss_foxglove_schema_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/foxglove/schemas/*.json)
set(pss_foxglove_schemas_cpp ${CMAKE_CURRENT_BINARY_DIR}/foxglove_schemas.cpp)
add_custom_command(
  OUTPUT ${pss_foxglove_schemas_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${pss_foxglove_schemas_cpp} "-DFILES=${pss_foxglove_schema_files}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/foxglove/embed_schemas.cmake
  DEPENDS ${pss_foxglove_schema_files} ${CMAKE_CURRENT_SOURCE_DIR}/foxglove/embed_schemas.cmake
  COMMENT "Embedding the Foxglove schemas"
  VERBATIM)

add_library(pss_server STATIC
  src/connections.cpp
  src/demo_robot.cpp
  src/foxglove_messages.cpp
  src/foxglove_server.cpp
  src/frame_routes.cpp
  src/http_server.cpp
  src/render_pool.cpp
  src/stream_hub.cpp
  ${pss_web_cpp}
  ${pss_foxglove_schemas_cpp}
)
add_library(pss::server ALIAS pss_server)
target_include_directories(pss_server PUBLIC include PRIVATE src)
target_link_libraries(pss_server PUBLIC pss::service pss::renderer PkgConfig::HTTPLIB
                                        Threads::Threads pss_options
                                 PRIVATE pss::http_framer pss::foxglove_protocol Boost::headers)
# the Foxglove server alone, out of the unity batches: Boost.Beast is the heaviest header here, and
# an edit of another server source then does not compile it again
set_source_files_properties(src/foxglove_server.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

# the command-line front end; the HTTP service (pss_server) joins it here
add_library(pss_cli STATIC
  src/cli/args.cpp
  src/cli/cmd_bridge.cpp
  src/cli/evaluation_output.cpp
  src/cli/cmd_evaluate.cpp
  src/cli/cmd_experiment.cpp
  src/cli/cmd_frames.cpp
  src/cli/cmd_import.cpp
  src/cli/cmd_plan.cpp
  src/cli/cmd_predict.cpp
  src/cli/cmd_render.cpp
  src/cli/cmd_scan.cpp
  src/cli/cmd_serve.cpp
  src/cli/cmd_simulate.cpp
  src/cli/reference_options.cpp
  src/cli/world_options.cpp
)
target_include_directories(pss_cli PUBLIC src)
target_compile_definitions(pss_cli PRIVATE PSS_SAMPLES_DIR="${CMAKE_SOURCE_DIR}/samples")
target_link_libraries(pss_cli PUBLIC pss::predictor pss::renderer pss_server pss::bridge
                                     pss::bridge_mqtt pss::bridge_ros pss_options)

add_executable(pss src/main.cpp)
target_link_libraries(pss PRIVATE pss_cli)
target_compile_definitions(pss PRIVATE PSS_VERSION="${PROJECT_VERSION}")
