cmake_minimum_required(VERSION 3.22)
project(ulna VERSION 0.1.0 DESCRIPTION "Teleoperation for dual-arm robots with five-finger hands" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# Warnings are errors on every target (the library, the adapters, the CLI, tests, peers and
# benches); generated DDS code is compiled with -w and its headers are system headers.
option(ULNA_WERROR "Treat warnings as errors" ON)
add_compile_options(-Wall -Wextra -Wpedantic)
if(ULNA_WERROR)
  add_compile_options(-Werror)
endif()

# A missing dependency fails the configure step, so that a build never silently drops the
# simulator, the viewer, the nodes, the peers or their tests. -DULNA_REQUIRE_ALL=OFF builds
# what it can (with a warning for each part left out).
option(ULNA_REQUIRE_ALL "Fail when an optional dependency is missing" ON)
function(ulna_missing)
  string(JOIN "" what ${ARGN})
  if(ULNA_REQUIRE_ALL)
    message(FATAL_ERROR "ulna: ${what}\n  scripts/setup.sh installs it (make setup), or configure with -DULNA_REQUIRE_ALL=OFF to build without it")
  else()
    message(WARNING "ulna: ${what}")
  endif()
endfunction()

# Fuzzing (scripts/fuzz.sh, clang only): every target built with the fuzzer's coverage and
# ASan + UBSan; fuzz/ adds one libFuzzer binary per reader.
option(ULNA_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(ULNA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ulna: -DULNA_FUZZ=ON needs clang (CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Sanitizer builds (scripts/sanitize.sh): -DULNA_SANITIZE=address,undefined or thread.
set(ULNA_SANITIZE "" CACHE STRING "Sanitizers to build with (address,undefined | thread)")
if(ULNA_SANITIZE)
  add_compile_options(-fsanitize=${ULNA_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${ULNA_SANITIZE})
  if(ULNA_SANITIZE MATCHES "thread" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC warns that TSan does not model Boost.Asio's atomic_thread_fence (-Wtsan)
    add_compile_options(-Wno-tsan)
  endif()
endif()

option(ULNA_BUILD_APPS "Build the ulna command-line tool" ON)
option(ULNA_BUILD_TESTS "Build the test suite" ON)
option(ULNA_BUILD_BENCH "Build the Google Benchmark suite" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# ---------------------------------------------------------------------------------------
# ulna::ulna — the core: kinematics, retargeting, hand mapping, geometry, control.
# No I/O, no middleware, no simulator. Depends on Eigen only.
# ---------------------------------------------------------------------------------------
add_library(ulna
  src/kinematics/arm_kinematics.cpp
  src/kinematics/chain_classify.cpp
  src/kinematics/chain_frames.cpp
  src/kinematics/chain_closed_form.cpp
  src/kinematics/levenberg_marquardt.cpp
  src/kinematics/chain_solve.cpp
  src/kinematics/starts/seed_closed_form.cpp
  src/kinematics/starts/track.cpp
  src/kinematics/starts/quick_start.cpp
  src/kinematics/starts/closed_form_starts.cpp
  src/kinematics/starts/continuation.cpp
  src/kinematics/starts/kicks.cpp
  src/kinematics/chain_settle.cpp
  src/kinematics/seed_map.cpp
  src/robot_info.cpp
  src/recorded_robot.cpp
  src/robot_poses.cpp
  src/geometry/distance.cpp
  src/geometry/geometry_sim.cpp
  src/geometry/pair_rules.cpp
  src/control/controller.cpp
  src/control/mode_machine.cpp
  src/control/neck.cpp
  src/control/input_check.cpp
  src/control/retarget.cpp
  src/control/targets.cpp
  src/control/shaping.cpp
  src/control/avoidance.cpp
  src/control/interlock_brake.cpp
  src/scenarios.cpp
  src/hand/glove.cpp
  src/hand/webxr_hand.cpp
  src/operator.cpp
  src/hand/force_feedback.cpp
)
add_library(ulna::ulna ALIAS ulna)
target_include_directories(ulna PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(ulna PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ulna PUBLIC Eigen3::Eigen)
target_compile_options(ulna PRIVATE -fno-math-errno)
set_target_properties(ulna PROPERTIES EXPORT_NAME ulna)

# ---------------------------------------------------------------------------------------
# Adapters at the edge: JSON I/O (session files, CLI formats).
# ---------------------------------------------------------------------------------------
if(ULNA_BUILD_APPS OR ULNA_BUILD_TESTS OR ULNA_FUZZ)
  find_package(nlohmann_json 3.10 REQUIRED)
  find_package(PNG REQUIRED)
  add_library(ulna_io STATIC
    src/io/json_input.cpp
    src/io/pose_json.cpp
    src/io/png.cpp
    src/io/joint_json.cpp
    src/io/session_json.cpp
    src/io/glove_json.cpp
    src/io/operator_json.cpp
    src/io/bvh.cpp
    src/io/xr_input.cpp
    src/io/terminal_text.cpp
  )
  target_include_directories(ulna_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(ulna_io PUBLIC ulna nlohmann_json::nlohmann_json PNG::PNG)
  # run reports: the typed report and its serialiser, compared with each other, as HTML (JSON
  # only: no simulator)
  add_library(ulna_report STATIC src/teleop/run_report.cpp src/teleop/report_compare.cpp src/teleop/report_html.cpp)
  target_link_libraries(ulna_report PUBLIC ulna_io)
  # the HTML report's plots: uPlot (npm, MIT) inlined into the page, so the report stays one
  # self-contained file; without it the report draws its own SVG
  set(ULNA_UPLOT_DIR ${CMAKE_CURRENT_SOURCE_DIR}/web/node_modules/uplot)
  if(EXISTS ${ULNA_UPLOT_DIR}/dist/uPlot.iife.min.js AND EXISTS ${ULNA_UPLOT_DIR}/dist/uPlot.min.css)
    file(READ ${ULNA_UPLOT_DIR}/dist/uPlot.iife.min.js ULNA_UPLOT_JS)
    file(READ ${ULNA_UPLOT_DIR}/dist/uPlot.min.css ULNA_UPLOT_CSS)
    file(WRITE ${CMAKE_BINARY_DIR}/generated/report_assets.hpp
         "// Generated by CMakeLists.txt from web/node_modules/uplot (MIT licence, (c) Leon Sorokin).\n"
         "#pragma once\nnamespace ulna::teleop::assets {\n"
         "inline constexpr const char* kUplotJs = R\"ULNA_ASSET(${ULNA_UPLOT_JS})ULNA_ASSET\";\n"
         "inline constexpr const char* kUplotCss = R\"ULNA_ASSET(${ULNA_UPLOT_CSS})ULNA_ASSET\";\n}\n")
    target_include_directories(ulna_report PRIVATE ${CMAKE_BINARY_DIR}/generated)
    target_compile_definitions(ulna_report PUBLIC ULNA_HAVE_UPLOT=1)
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${ULNA_UPLOT_DIR}/dist/uPlot.iife.min.js)
  else()
    ulna_missing("web/node_modules/uplot missing (cd web && npm install); HTML reports draw plain SVG plots")
  endif()
endif()

# ---------------------------------------------------------------------------------------
# ulna_nodes — the distributed nodes' logic as plain code (supervisor, command gate, geometry
# answer): no DDS, no threads, no clock; the nodes in apps/ only move bytes to and from it.
# ---------------------------------------------------------------------------------------
add_library(ulna_nodes STATIC src/nodes/control_supervisor.cpp src/nodes/robot_gate.cpp src/nodes/geometry_answer.cpp)
target_include_directories(ulna_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ulna_nodes PUBLIC ulna)

# ---------------------------------------------------------------------------------------
# ulna::sim — the robot simulated in MuJoCo, headless stereo rendering (EGL).
# ---------------------------------------------------------------------------------------
find_package(mujoco QUIET)
find_package(OpenGL QUIET COMPONENTS EGL)
if(mujoco_FOUND AND TARGET OpenGL::EGL)
  add_library(ulna_sim
    src/sim/mujoco_model.cpp
    src/sim/guarded_load.cpp
    src/sim/sim_robot.cpp
    src/sim/offscreen_renderer.cpp
    src/sim/geometry_from_mujoco.cpp
    src/sim/robot_context.cpp
    src/sim/grasp.cpp
    src/sim/arm_chain_mujoco.cpp
  )
  add_library(ulna::sim ALIAS ulna_sim)
  # its headers are in src/sim/ (not installed: the installed include tree is the core's only)
  target_include_directories(ulna_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(ulna_sim PUBLIC ulna ulna_io mujoco::mujoco PRIVATE OpenGL::EGL)
  target_compile_definitions(ulna_sim PRIVATE
    ULNA_SOURCE_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models"
    ULNA_INSTALLED_MODEL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/ulna/models")
  set(ULNA_HAVE_SIM ON)
  # demonstration episodes (docs/episodes.md): HDF5's C API (Debian's libhdf5-dev), the model's
  # hash by OpenSSL
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(HDF5 IMPORTED_TARGET hdf5)
  pkg_check_modules(FFMPEG IMPORTED_TARGET libavformat libavcodec libswscale libavutil)
  find_package(OpenSSL)
  if(NOT HDF5_FOUND OR NOT OpenSSL_FOUND OR NOT FFMPEG_FOUND)
    message(FATAL_ERROR "ulna: HDF5 (C), FFmpeg's libraries or OpenSSL not found (apt-get install libhdf5-dev "
                        "libavformat-dev libavcodec-dev libswscale-dev libssl-dev; scripts/setup.sh); ulna run records "
                        "its episodes with them")
  endif()
  add_library(ulna_episode STATIC src/episode/h5.cpp src/episode/episode_file.cpp src/episode/video.cpp)
  target_include_directories(ulna_episode PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(ulna_episode PUBLIC PkgConfig::HDF5 nlohmann_json::nlohmann_json PRIVATE ulna_io PkgConfig::FFMPEG)
  add_library(ulna_teleop STATIC src/teleop/teleop.cpp src/teleop/loop.cpp src/teleop/loop_priority.cpp src/teleop/sources.cpp src/teleop/run_metrics.cpp
    src/taps/run_taps.cpp src/taps/metrics_tap.cpp src/taps/session_recorder.cpp
    src/taps/xr_latency.cpp src/taps/xr_elbows.cpp src/taps/xr_hands.cpp src/taps/xr_hand_poses.cpp
    src/taps/progress.cpp src/taps/episode_tap.cpp src/taps/episode_recorder.cpp
    src/replay/episode_replay.cpp)
  target_link_libraries(ulna_teleop PUBLIC ulna_sim ulna_io ulna_report ulna_episode PRIVATE OpenSSL::Crypto)
  target_compile_definitions(ulna_teleop PRIVATE ULNA_VERSION="${PROJECT_VERSION}")
  install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/ulna/models)
else()
  ulna_missing("MuJoCo or EGL not found (apt-get install libmujoco-dev libqhull-dev libegl-dev); "
                  "the simulated robot is not built")
  set(ULNA_HAVE_SIM OFF)
endif()

# ---------------------------------------------------------------------------------------
# The viewer: HTTP and WebSocket (Boost.Beast), JPEG stereo frames, three.js from npm.
# ---------------------------------------------------------------------------------------
find_package(Boost 1.74 QUIET)
find_package(JPEG QUIET)
find_package(Threads REQUIRED)
if(Boost_FOUND AND JPEG_FOUND)
  find_package(OpenSSL REQUIRED)  # HTTPS and WSS (--tls), and the self-signed certificate
  add_library(ulna_viewer STATIC src/viewer/viewer_server.cpp src/viewer/http_handler.cpp src/viewer/tls.cpp
              src/viewer/qr_text.cpp)
  target_include_directories(ulna_viewer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(ulna_viewer PUBLIC Boost::boost JPEG::JPEG Threads::Threads OpenSSL::SSL OpenSSL::Crypto)
  # the headset URL as a QR code in the terminal (docs/xr.md), optional
  find_package(PkgConfig QUIET)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(QRENCODE QUIET IMPORTED_TARGET libqrencode)
  endif()
  if(QRENCODE_FOUND)
    target_link_libraries(ulna_viewer PRIVATE PkgConfig::QRENCODE)
    target_compile_definitions(ulna_viewer PRIVATE ULNA_HAVE_QRENCODE=1)
  else()
    ulna_missing("libqrencode not found (apt-get install libqrencode-dev); the headset URL is printed without its QR code")
  endif()
  # the front end, with three.js from web/node_modules (npm install in web/; no CDN)
  set(ULNA_WEB_DIR ${CMAKE_BINARY_DIR}/web)
  file(MAKE_DIRECTORY ${ULNA_WEB_DIR})
  foreach(f index.html app.js xr.html xr.js xr_status.js)
    configure_file(web/${f} ${ULNA_WEB_DIR}/${f} COPYONLY)
  endforeach()
  foreach(f three.module.js three.core.js)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/web/node_modules/three/build/${f})
      configure_file(web/node_modules/three/build/${f} ${ULNA_WEB_DIR}/${f} COPYONLY)
    else()
      ulna_missing("web/node_modules/three missing (cd web && npm install); the viewer page cannot draw")
    endif()
  endforeach()
  # three.js's orbit controls (the page's camera), served flat beside three.module.js
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/web/node_modules/three/examples/jsm/controls/OrbitControls.js)
    configure_file(web/node_modules/three/examples/jsm/controls/OrbitControls.js ${ULNA_WEB_DIR}/OrbitControls.js COPYONLY)
  endif()
  # uPlot (the page's live plots)
  foreach(f uPlot.esm.js uPlot.min.css)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/web/node_modules/uplot/dist/${f})
      configure_file(web/node_modules/uplot/dist/${f} ${ULNA_WEB_DIR}/${f} COPYONLY)
    else()
      ulna_missing("web/node_modules/uplot missing (cd web && npm install); the viewer page has no plots")
    endif()
  endforeach()
  # qrcode-generator (the desktop page's QR code of the headset URL, docs/viewer.md)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/web/node_modules/qrcode-generator/dist/qrcode.mjs)
    configure_file(web/node_modules/qrcode-generator/dist/qrcode.mjs ${ULNA_WEB_DIR}/qrcode.mjs COPYONLY)
  else()
    ulna_missing("web/node_modules/qrcode-generator missing (cd web && npm install); the viewer page shows no QR code")
  endif()
else()
  ulna_missing("Boost or libjpeg not found (apt-get install libboost-dev libjpeg-dev); no viewer")
endif()

if(TARGET ulna_viewer AND TARGET ulna_teleop)
  target_sources(ulna_teleop PRIVATE src/taps/viewer_feed.cpp src/taps/live_view.cpp src/replay/episode_view.cpp)
  target_link_libraries(ulna_teleop PUBLIC ulna_viewer)
  target_compile_definitions(ulna_teleop PRIVATE ULNA_HAVE_VIEWER=1 ULNA_BUILD_WEB_DIR="${ULNA_WEB_DIR}")
  target_compile_definitions(ulna_teleop INTERFACE ULNA_HAVE_VIEWER=1)
endif()

# ---------------------------------------------------------------------------------------
# ulna_dds — nodes on Fast DDS 2.9: messages from idl/ generated by fastddsgen at build
# time (ROS 2 type naming), QoS profiles, signed commands (HMAC-SHA256, OpenSSL).
# ---------------------------------------------------------------------------------------
find_package(fastrtps 2.9 QUIET)
find_program(FASTDDSGEN fastddsgen)
find_package(OpenSSL QUIET)
if(fastrtps_FOUND AND FASTDDSGEN AND OpenSSL_FOUND)
  set(ULNA_IDL_OUT ${CMAKE_BINARY_DIR}/idl_gen)
  file(MAKE_DIRECTORY ${ULNA_IDL_OUT})
  set(ULNA_IDL_SOURCES ${ULNA_IDL_OUT}/ulna_msgs.cxx ${ULNA_IDL_OUT}/ulna_msgsPubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${ULNA_IDL_SOURCES} ${ULNA_IDL_OUT}/ulna_msgs.h ${ULNA_IDL_OUT}/ulna_msgsPubSubTypes.h
    COMMAND ${FASTDDSGEN} -typeros2 -replace -d ${ULNA_IDL_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/idl/ulna_msgs.idl
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/idl/ulna_msgs.idl
    COMMENT "fastddsgen: idl/ulna_msgs.idl"
    VERBATIM)
  add_library(ulna_dds STATIC ${ULNA_IDL_SOURCES}
    src/dds/command_auth.cpp src/dds/topics.cpp src/dds/endpoint.cpp src/dds/convert.cpp)
  target_include_directories(ulna_dds SYSTEM PUBLIC ${ULNA_IDL_OUT})
  target_include_directories(ulna_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(ulna_dds PUBLIC ulna fastrtps fastcdr OpenSSL::Crypto)
  set_source_files_properties(${ULNA_IDL_SOURCES} PROPERTIES COMPILE_OPTIONS "-w")
  set(ULNA_HAVE_DDS ON)
  # Unitree's low-level messages (docs/unitree.md): their type names, generated without ROS 2
  # naming, and Unitree's CRC-32
  set(ULNA_UNITREE_SOURCES ${ULNA_IDL_OUT}/unitree_hg.cxx ${ULNA_IDL_OUT}/unitree_hgPubSubTypes.cxx
                           ${ULNA_IDL_OUT}/unitree_go.cxx ${ULNA_IDL_OUT}/unitree_goPubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${ULNA_UNITREE_SOURCES} ${ULNA_IDL_OUT}/unitree_hg.h ${ULNA_IDL_OUT}/unitree_hgPubSubTypes.h
           ${ULNA_IDL_OUT}/unitree_go.h ${ULNA_IDL_OUT}/unitree_goPubSubTypes.h
    COMMAND ${FASTDDSGEN} -replace -d ${ULNA_IDL_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/idl/unitree_hg.idl
            ${CMAKE_CURRENT_SOURCE_DIR}/idl/unitree_go.idl
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/idl/unitree_hg.idl ${CMAKE_CURRENT_SOURCE_DIR}/idl/unitree_go.idl
    COMMENT "fastddsgen: idl/unitree_hg.idl idl/unitree_go.idl"
    VERBATIM)
  add_library(ulna_unitree STATIC ${ULNA_UNITREE_SOURCES} src/unitree/crc.cpp src/unitree/motor_boards.cpp
    src/unitree/onboard_controller.cpp
    src/unitree/supervisor.cpp src/unitree/unitree_robot.cpp src/unitree/dex3_touch.cpp)
  target_include_directories(ulna_unitree SYSTEM PUBLIC ${ULNA_IDL_OUT})
  target_include_directories(ulna_unitree PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(ulna_unitree PUBLIC ulna_dds fastrtps fastcdr nlohmann_json::nlohmann_json)
  set_source_files_properties(${ULNA_UNITREE_SOURCES} PROPERTIES COMPILE_OPTIONS "-w")
  # Unitree's request/response API (the motion switcher) and the preflight `ulna unitree check`
  # (docs/unitree.md)
  set(ULNA_UNITREE_API_SOURCES ${ULNA_IDL_OUT}/unitree_api.cxx ${ULNA_IDL_OUT}/unitree_apiPubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${ULNA_UNITREE_API_SOURCES} ${ULNA_IDL_OUT}/unitree_api.h ${ULNA_IDL_OUT}/unitree_apiPubSubTypes.h
    COMMAND ${FASTDDSGEN} -replace -d ${ULNA_IDL_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/idl/unitree_api.idl
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/idl/unitree_api.idl
    COMMENT "fastddsgen: idl/unitree_api.idl"
    VERBATIM)
  target_sources(ulna_unitree PRIVATE ${ULNA_UNITREE_API_SOURCES} src/unitree/motion_switcher.cpp src/unitree/preflight.cpp)
  set_source_files_properties(${ULNA_UNITREE_API_SOURCES} PROPERTIES COMPILE_OPTIONS "-w")
else()
  ulna_missing("Fast DDS 2.9, fastddsgen or OpenSSL not found "
                  "(apt-get install libfastrtps-dev fastddsgen libssl-dev); no distributed nodes")
  set(ULNA_HAVE_DDS OFF)
endif()

# ---------------------------------------------------------------------------------------
# ulna_programs — the processes ulna runs: `ulna run`'s body and every `ulna node` program,
# each wired from the layers above (src/programs/); apps/ulna parses options and calls one.
# ---------------------------------------------------------------------------------------
if(TARGET ulna_sim AND TARGET ulna_teleop)
  add_library(ulna_programs STATIC src/programs/stop_signals.cpp src/programs/run_command.cpp
    src/programs/run_summary.cpp src/programs/unitree_run.cpp src/programs/operator_tools.cpp
    src/programs/chain_tools.cpp src/programs/geometry_tools.cpp)
  target_include_directories(ulna_programs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(ulna_programs PUBLIC ulna_sim ulna_teleop nlohmann_json::nlohmann_json)
  if(ULNA_HAVE_DDS)
    target_sources(ulna_programs PRIVATE src/programs/node_common.cpp src/programs/operator_node.cpp
      src/programs/control_node.cpp src/programs/recorder_node.cpp src/programs/robot_node.cpp
      src/programs/unitree_robot_node.cpp src/programs/geometry_node.cpp)
    if(TARGET ulna_viewer)
      target_sources(ulna_programs PRIVATE src/programs/viewer_node.cpp)
    endif()
    target_link_libraries(ulna_programs PUBLIC ulna_dds ulna_nodes ulna_unitree)
    target_compile_definitions(ulna_programs PUBLIC ULNA_HAVE_DDS=1 ULNA_HAVE_UNITREE=1)
  endif()
endif()

find_package(fcl 0.7 QUIET)
if(fcl_FOUND)
  add_library(ulna_fcl_peer STATIC bench/peers/fcl_pairs.cpp)
  target_include_directories(ulna_fcl_peer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/bench)
  target_link_libraries(ulna_fcl_peer PUBLIC ulna fcl)
else()
  ulna_missing("FCL 0.7 not found (apt-get install libfcl-dev); FCL cross-checks disabled")
endif()

find_package(orocos_kdl QUIET)
if(orocos_kdl_FOUND)
  message(STATUS "ulna: KDL found, peer benchmarks enabled")
  add_library(ulna_peers STATIC bench/peers/kdl_arm.cpp)
  target_include_directories(ulna_peers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/bench ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(ulna_peers PUBLIC ulna ${orocos_kdl_LIBRARIES})
else()
  ulna_missing("orocos KDL not found (apt-get install liborocos-kdl-dev); peer benchmarks disabled")
endif()

if(ULNA_BUILD_APPS)
  add_subdirectory(apps/ulna)
  if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
    # the user-space link emulator for scripts/netns-run.sh (kernels without sch_netem)
    if(TARGET ulna_viewer)  # a viewer client for soak tests and measurements (scripts/soak.sh)
      add_executable(ulna_ws_probe tools/ws_probe.cpp)
      target_link_libraries(ulna_ws_probe PRIVATE Boost::boost Threads::Threads)
      set_target_properties(ulna_ws_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
    endif()
    add_executable(ulna_linkem tools/linkem.cpp)
      set_target_properties(ulna_linkem PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  endif()
endif()

if(ULNA_FUZZ)
  add_subdirectory(fuzz)
endif()

if(ULNA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(ULNA_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    ulna_missing("Google Benchmark not found (apt-get install libbenchmark-dev); bench/ skipped")
  endif()
endif()

# ---------------------------------------------------------------------------------------
# Install: headers, the core library and an exported ulna::ulna CMake package.
# ---------------------------------------------------------------------------------------
install(TARGETS ulna EXPORT ulnaTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ulna DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT ulnaTargets NAMESPACE ulna:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ulna)
configure_package_config_file(cmake/ulnaConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/ulnaConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ulna)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/ulnaConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/ulnaConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/ulnaConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ulna)
