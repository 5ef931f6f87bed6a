cmake_minimum_required(VERSION 3.25)
project(pss VERSION 0.1.0 DESCRIPTION "Predictive simulation for visualizing remote robots" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(CTest)

option(PSS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PSS_BUILD_BENCHMARKS "Build the pss_bench target" ON)
option(PSS_FUZZ "Build the libFuzzer targets (clang; see scripts/fuzz.sh)" OFF)
# Unity builds: each target's sources compiled in batches of up to 8 in one compiler run, so that
# the heavy headers nearly every test and server file includes (cpp-httplib, nlohmann-json,
# GoogleTest) are parsed, and their templates instantiated, once per batch instead of once per
# file: a clean build of everything takes 3.8 instead of 9.5 minutes on 2 cores.
# -DPSS_UNITY_BUILD=OFF compiles file by file (quicker rebuilds after editing one file).
option(PSS_UNITY_BUILD "Compile each target's sources in batches (faster clean builds)" ON)
if(PSS_UNITY_BUILD AND NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
endif()

# one place for warnings and sanitizer flags, applied to every target of the project
add_library(pss_options INTERFACE)
target_compile_options(pss_options INTERFACE -Wall -Wextra -Wpedantic)
if(CMAKE_UNITY_BUILD)
  # GCC warns when a class of a file that is not the compiler's main file has a field of a type
  # in an anonymous namespace, as such a file is usually a header included by several sources;
  # in a unity batch each source is included exactly once, so the warning has no case to guard
  target_compile_options(pss_options INTERFACE $<$<CXX_COMPILER_ID:GNU>:-Wno-subobject-linkage>)
endif()
if(PSS_SANITIZE)
  target_compile_options(pss_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                               -fno-sanitize-recover=undefined)
  target_link_options(pss_options INTERFACE -fsanitize=address,undefined)
endif()
if(PSS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PSS_FUZZ needs clang (CXX=clang++-14)")
  endif()
  # coverage for libFuzzer and the sanitizers in everything; the targets link the fuzzer itself
  target_compile_options(pss_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                                               -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(pss_options INTERFACE -fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
# the Foxglove WebSocket server: Boost.Beast (header-only, Debian's libboost-dev)
find_package(Boost 1.74 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
# many replicas: the syncs through NATS JetStream (Debian's C client)
pkg_check_modules(NATS IMPORTED_TARGET libnats)
if(NOT NATS_FOUND)
  message(FATAL_ERROR "libnats not found (pss serve --nats needs it): run scripts/setup.sh or "
                      "apt-get install libnats-dev")
endif()
# the bridges (bridge/): MQTT for VDA 5050 fleets
pkg_check_modules(MOSQUITTO IMPORTED_TARGET libmosquitto)
if(NOT MOSQUITTO_FOUND)
  message(FATAL_ERROR "libmosquitto not found (pss bridge vda5050 needs it): run scripts/setup.sh "
                      "or apt-get install libmosquitto-dev")
endif()
# ROS 1 for `pss bridge ros` and `pss import rosbag`: Debian's roscpp, message packages and rosbag
# storage (whose pkg-config file names a pluginlib.pc that Debian does not ship, so its headers
# are found here one by one: Debian puts each under include/NAME/NAME/)
pkg_check_modules(ROSCPP IMPORTED_TARGET roscpp)
find_path(PSS_ROS_MSGS_INCLUDE NAMES nav_msgs/Odometry.h geometry_msgs/PoseWithCovarianceStamped.h)
find_path(PSS_SENSOR_MSGS_INCLUDE sensor_msgs/LaserScan.h)
find_path(PSS_ROSBAG_INCLUDE rosbag/bag.h)
find_library(PSS_ROSBAG_STORAGE_LIB rosbag_storage)
find_library(PSS_CONSOLE_BRIDGE_LIB console_bridge)
set(pss_rosbag_includes "")
foreach(dep pluginlib class_loader rcpputils rcutils ament_index_cpp)
  find_path(PSS_${dep}_INCLUDE ${dep} PATHS /usr/include/${dep} NO_DEFAULT_PATH)
  list(APPEND pss_rosbag_includes ${PSS_${dep}_INCLUDE})
endforeach()
if(NOT ROSCPP_FOUND OR NOT PSS_ROS_MSGS_INCLUDE OR NOT PSS_SENSOR_MSGS_INCLUDE
   OR NOT PSS_ROSBAG_INCLUDE OR NOT PSS_ROSBAG_STORAGE_LIB OR NOT PSS_CONSOLE_BRIDGE_LIB
   OR NOT PSS_pluginlib_INCLUDE
   OR NOT PSS_class_loader_INCLUDE OR NOT PSS_rcpputils_INCLUDE OR NOT PSS_rcutils_INCLUDE
   OR NOT PSS_ament_index_cpp_INCLUDE)
  message(FATAL_ERROR "ROS 1 not found (pss bridge ros and pss import rosbag need it): run "
                      "scripts/setup.sh or apt-get install libroscpp-dev libgeometry-msgs-dev "
                      "libnav-msgs-dev libsensor-msgs-dev librosbag-storage-dev")
endif()
add_library(pss_ros1 INTERFACE)
target_include_directories(pss_ros1 SYSTEM INTERFACE ${PSS_ROS_MSGS_INCLUDE} ${PSS_SENSOR_MSGS_INCLUDE}
                                                     ${PSS_ROSBAG_INCLUDE} ${pss_rosbag_includes})
target_link_libraries(pss_ros1 INTERFACE PkgConfig::ROSCPP ${PSS_ROSBAG_STORAGE_LIB}
                                         ${PSS_CONSOLE_BRIDGE_LIB})

# where the bundled models live, for defaults and tests
set(PSS_MODELS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/models")
set(PSS_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared")

add_subdirectory(predictor)
add_subdirectory(renderer)
add_subdirectory(bridge)
add_subdirectory(server)

if(BUILD_TESTING)
  add_subdirectory(tests)
elseif(PSS_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# In a unity batch a file that includes cpp-httplib (and through it <resolv.h>, which defines
# `_res` as a macro) can come before one that includes Eigen, whose headers name parameters
# `_res`: every file of a batch starts with that macro undefined, as it does when compiled alone.
function(pss_unity_sources_start_clean dir)
  get_property(targets DIRECTORY "${dir}" PROPERTY BUILDSYSTEM_TARGETS)
  foreach(target IN LISTS targets)
    get_target_property(type ${target} TYPE)
    if(NOT type STREQUAL "INTERFACE_LIBRARY" AND NOT type STREQUAL "UTILITY")
      set_property(TARGET ${target} PROPERTY UNITY_BUILD_CODE_BEFORE_INCLUDE "#undef _res")
    endif()
  endforeach()
  get_property(subdirs DIRECTORY "${dir}" PROPERTY SUBDIRECTORIES)
  foreach(subdir IN LISTS subdirs)
    pss_unity_sources_start_clean("${subdir}")
  endforeach()
endfunction()
pss_unity_sources_start_clean("${CMAKE_CURRENT_SOURCE_DIR}")

# install: pss, the bundled models and samples (PREFIX/share/pss, where an installed pss looks),
# the systemd unit and an example of its environment file
include(GNUInstallDirs)
install(TARGETS pss RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/pss/models
        FILES_MATCHING PATTERN "*.json" PATTERN "*.obj" PATTERN "*.mtl" PATTERN "*.md")
install(DIRECTORY samples/missions samples/experiment samples/ros samples/vda5050
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pss/samples USE_SOURCE_PERMISSIONS
        PATTERN "__pycache__" EXCLUDE)
install(FILES deploy/pss.service DESTINATION lib/systemd/system)
install(FILES deploy/pss.env DESTINATION ${CMAKE_INSTALL_DATADIR}/pss)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

# cpack: a Debian package whose Depends come from the libraries pss links (dpkg-shlibdeps)
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME pss)
set(CPACK_PACKAGE_VENDOR "PSS developers")
set(CPACK_PACKAGE_CONTACT "PSS developers <pss@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
# one string (set() with several strings would make a list, its ';' shown in the Description)
string(CONCAT CPACK_PACKAGE_DESCRIPTION
    "Predicts where a remote robot is between sparse, lossy sync packets by simulating its planner,\n"
    "collision avoidance and sensors (predictive simulation scheme), and renders it off-screen\n"
    "(OSMesa or EGL) for browser viewers, MJPEG dashboards and frame comparisons.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Mesa's drivers are loaded at run time (EGL), not linked: recommended, not found by shlibdeps
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "libegl-mesa0, libgl1-mesa-dri")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "python3-matplotlib")
include(CPack)
