find_package(GTest REQUIRED)
include(GoogleTest)
# the `dds` label's programs (Cyclone DDS robots, four-node runs): the sanitizer builds, which do
# not run that label, leave them out
option(ULNA_SLOW_TESTS "Build the dds label's test programs" ON)

# Every test carries one label (make test runs `unit` first, then the rest; docs/hardening.md, "Guard rails in CI"):
#   unit     in one process, no real-time waits: seconds for the whole label
#   cli      runs ulna's programs as a user would (files, exit codes, DDS nodes on one machine)
#   dds      real time across processes or network namespaces over DDS (four nodes, Unitree's wire)
#   browser  a real Chromium driving the pages (the viewer, the headset's, the episode's)
#   slow     the rest that takes minutes or other programs: Python readers, the README's commands,
#            the install
# COST: a program whose tests take seconds each; ctest -j starts them first (on a new clone,
# before it has measured any), so that none is left to run alone at the end.
function(ulna_test name)
  cmake_parse_arguments(T "" "LABEL;COST" "SOURCES;LIBS" ${ARGN})
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  if(NOT T_COST)
    set(T_COST 0)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${T_LABEL} COST ${T_COST})
endfunction()

ulna_test(test_arm_kinematics SOURCES kinematics/test_arm_kinematics.cpp kinematics/test_seed_errata.cpp LIBS ulna)
ulna_test(test_stats SOURCES core/test_stats.cpp LIBS ulna)
ulna_test(test_fast_atan2 SOURCES kinematics/test_fast_atan2.cpp LIBS ulna)
target_include_directories(test_fast_atan2 PRIVATE ${PROJECT_SOURCE_DIR}/src)
ulna_test(test_fast_sincos SOURCES kinematics/test_fast_sincos.cpp LIBS ulna)
target_include_directories(test_fast_sincos PRIVATE ${PROJECT_SOURCE_DIR}/src)
add_library(ulna_allocation_counter STATIC support/allocation_counter.cpp)
target_include_directories(ulna_allocation_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
ulna_test(test_realtime_ik SOURCES kinematics/test_realtime_ik.cpp LIBS ulna ulna_allocation_counter)
target_compile_definitions(test_realtime_ik PRIVATE EIGEN_RUNTIME_NO_MALLOC)
ulna_test(test_pose_json SOURCES io/test_pose_json.cpp LIBS ulna_io)
ulna_test(test_json_input SOURCES io/test_json_input.cpp LIBS ulna_io)
ulna_test(test_terminal_text SOURCES io/test_terminal_text.cpp LIBS ulna_io)
ulna_test(test_readers SOURCES io/test_readers.cpp LIBS ulna_io ulna_report)
if(TARGET ulna_peers)
  ulna_test(test_kdl_peer SOURCES kinematics/test_kdl_peer.cpp LIBS ulna_peers)
endif()

if(TARGET ulna_cli)
  ulna_test(test_cli SOURCES cli/test_cli.cpp LIBS nlohmann_json::nlohmann_json LABEL cli)
  target_compile_definitions(test_cli PRIVATE ULNA_CLI="$<TARGET_FILE:ulna_cli>"
                                              ULNA_BENCH_CLI="$<TARGET_FILE:ulna_bench_cli>"
                                              ULNA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_cli ulna_cli ulna_bench_cli)
  if(TARGET ulna_peers)
    target_compile_definitions(test_cli PRIVATE ULNA_HAVE_KDL=1)
  endif()
  if(TARGET ulna_sim)
    target_compile_definitions(test_cli PRIVATE ULNA_HAVE_SIM=1)
  endif()
  # real processes signalled mid-run (docs/teleoperation.md, "How a run ends"): real time, serial
  if(TARGET ulna_sim AND TARGET ulna_dds AND TARGET ulna_episode)
    add_executable(test_signals cli/test_signals.cpp)
    target_link_libraries(test_signals PRIVATE nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
    target_compile_definitions(test_signals PRIVATE ULNA_CLI="$<TARGET_FILE:ulna_cli>")
    add_dependencies(test_signals ulna_cli)
    gtest_discover_tests(test_signals DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS cli)
  endif()
endif()

# The installed package: install to a scratch prefix, build examples/ against it, run it.
add_test(NAME install_and_build_example
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${PROJECT_SOURCE_DIR}/cmake/test_install.cmake)
set_tests_properties(install_and_build_example PROPERTIES TIMEOUT 600 LABELS slow)

if(TARGET ulna_sim)
  # the guard the real-time tests count allocations with: malloc from any library, operator new
  ulna_test(test_allocation_counter SOURCES support/test_allocation_counter.cpp LIBS ulna_sim ulna_allocation_counter)
  ulna_test(test_sim_robot SOURCES sim/test_sim_robot.cpp LIBS ulna_sim)
  ulna_test(test_guarded_load SOURCES sim/test_guarded_load.cpp LIBS ulna_sim)
  ulna_test(test_arm_chain SOURCES kinematics/test_arm_chain.cpp LIBS ulna_sim ulna_allocation_counter)
  target_compile_definitions(test_arm_chain PRIVATE ULNA_SOURCE_DIR="${PROJECT_SOURCE_DIR}" EIGEN_RUNTIME_NO_MALLOC)
  target_compile_definitions(test_sim_robot PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
endif()

if(TARGET ulna_fcl_peer)
  ulna_test(test_distance SOURCES geometry/test_distance.cpp LIBS ulna_fcl_peer)
endif()

if(TARGET ulna_sim AND TARGET ulna_fcl_peer AND TARGET ulna_peers)
  ulna_test(test_geometry_sim SOURCES geometry/test_geometry_sim.cpp LIBS ulna_sim ulna_fcl_peer ulna_peers)
  target_compile_definitions(test_geometry_sim PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
  ulna_test(test_realtime_geometry SOURCES geometry/test_realtime_geometry.cpp LIBS ulna_sim ulna_allocation_counter)
  target_compile_definitions(test_realtime_geometry PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models" EIGEN_RUNTIME_NO_MALLOC)
endif()

ulna_test(test_control_parts SOURCES control/test_control_parts.cpp LIBS ulna_io)
ulna_test(test_stages SOURCES control/test_stages.cpp LIBS ulna)
ulna_test(test_input_gate SOURCES control/test_input_gate.cpp LIBS ulna)
ulna_test(test_stage_order SOURCES docs/test_stage_order.cpp LIBS ulna)
target_compile_definitions(test_stage_order PRIVATE ULNA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
ulna_test(test_episode_schema SOURCES docs/test_episode_schema.cpp LIBS ulna)
target_include_directories(test_episode_schema PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(test_episode_schema PRIVATE ULNA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET ulna_teleop)
  ulna_test(test_teleop SOURCES control/test_teleop.cpp LIBS ulna_teleop COST 10)
  target_compile_definitions(test_teleop PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
  ulna_test(test_run_report SOURCES control/test_run_report.cpp LIBS ulna_teleop)
  target_include_directories(test_run_report PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(test_run_report PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
  ulna_test(test_run_end SOURCES control/test_run_end.cpp LIBS ulna_teleop)
  target_include_directories(test_run_end PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(test_run_end PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
  ulna_test(test_stop_meter SOURCES control/test_stop_meter.cpp LIBS ulna_teleop)
  target_include_directories(test_stop_meter PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(test_stop_meter PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
  ulna_test(test_input_faults SOURCES control/test_input_faults.cpp LIBS ulna_teleop)
  target_compile_definitions(test_input_faults PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
  ulna_test(test_neck SOURCES control/test_neck.cpp LIBS ulna_teleop)
  target_compile_definitions(test_neck PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models" ULNA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  ulna_test(test_avoidance SOURCES control/test_avoidance.cpp LIBS ulna_teleop COST 10)
  target_compile_definitions(test_avoidance PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models"
                             ULNA_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  ulna_test(test_realtime_cycle SOURCES control/test_realtime_cycle.cpp LIBS ulna_sim ulna_allocation_counter ${CMAKE_DL_LIBS})
  target_compile_definitions(test_realtime_cycle PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models" EIGEN_RUNTIME_NO_MALLOC)
  ulna_test(test_loop_realtime SOURCES control/test_loop_realtime.cpp LIBS ulna_teleop ulna_allocation_counter ${CMAKE_DL_LIBS})
  target_compile_definitions(test_loop_realtime PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
endif()

ulna_test(test_hand SOURCES hand/test_hand.cpp LIBS ulna_io)
if(TARGET ulna_sim)
  ulna_test(test_supervisors SOURCES nodes/test_supervisors.cpp LIBS ulna_nodes ulna_sim)
  target_compile_definitions(test_supervisors PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
endif()

ulna_test(test_operator SOURCES operator/test_operator.cpp LIBS ulna)
ulna_test(test_xr_input SOURCES operator/test_xr_input.cpp LIBS ulna_io)
ulna_test(test_bvh SOURCES operator/test_bvh.cpp operator/test_bvh_conventions.cpp operator/test_bvh_skeletons.cpp LIBS ulna_io)
target_compile_definitions(test_bvh PRIVATE ULNA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The viewer in a real browser (Debian's Chromium, playwright-core from web/node_modules).
find_program(NODE_PROGRAM node)
if(TARGET ulna_viewer AND (NOT NODE_PROGRAM OR NOT EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/playwright-core))
  ulna_missing("node or web/node_modules/playwright-core not found (cd web && npm install); no browser tests")
endif()
if(TARGET ulna_cli AND TARGET ulna_viewer AND NODE_PROGRAM AND EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/playwright-core)
  add_test(NAME viewer_browser
    COMMAND ${NODE_PROGRAM} ${PROJECT_SOURCE_DIR}/web/test/viewer.test.mjs $<TARGET_FILE:ulna_cli>
            ${PROJECT_SOURCE_DIR}/models ${PROJECT_BINARY_DIR}/test-artifacts
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web)
  set_tests_properties(viewer_browser PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE LABELS browser)
  # the headset's page, with IWER's emulated Quest 3, driving ulna run --xr (docs/xr.md)
  add_test(NAME xr_browser
    COMMAND ${NODE_PROGRAM} ${PROJECT_SOURCE_DIR}/web/test/xr.test.mjs $<TARGET_FILE:ulna_cli>
            ${PROJECT_SOURCE_DIR}/models ${PROJECT_BINARY_DIR}/test-artifacts
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web)
  set_tests_properties(xr_browser PROPERTIES TIMEOUT 150 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE LABELS browser)
  # what each eye sees and the HUD's layout: the built /xr page against a stand-in stream of a
  # known pattern (docs/xr.md, "What each eye sees")
  add_test(NAME xr_eyes_browser
    COMMAND ${NODE_PROGRAM} ${PROJECT_SOURCE_DIR}/web/test/xr_eyes.test.mjs ${PROJECT_BINARY_DIR}/web ${PROJECT_BINARY_DIR}/test-artifacts
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web)
  set_tests_properties(xr_eyes_browser PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE LABELS browser)
  # the desktop page's QR code of the headset page, decoded by zbarimg (docs/viewer.md)
  add_test(NAME headset_qr_browser
    COMMAND ${NODE_PROGRAM} ${PROJECT_SOURCE_DIR}/web/test/headset_qr.test.mjs $<TARGET_FILE:ulna_cli>
            ${PROJECT_SOURCE_DIR}/models ${PROJECT_BINARY_DIR}/test-artifacts
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web)
  set_tests_properties(headset_qr_browser PROPERTIES TIMEOUT 150 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE LABELS browser)
  if(TARGET ulna_dds)
    add_test(NAME viewer_node_browser
      COMMAND ${NODE_PROGRAM} ${PROJECT_SOURCE_DIR}/web/test/viewer.test.mjs $<TARGET_FILE:ulna_cli>
              ${PROJECT_SOURCE_DIR}/models ${PROJECT_BINARY_DIR}/test-artifacts node
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web)
    set_tests_properties(viewer_node_browser PROPERTIES TIMEOUT 120 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE LABELS browser)
  endif()
endif()

# Episodes read by an independent reader: h5py, Debian's (python3-h5py, for Debian's python3)
find_program(ULNA_DEBIAN_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(TARGET ulna_cli AND TARGET ulna_teleop)
  set(ULNA_H5PY_OK 1)
  if(ULNA_DEBIAN_PYTHON3)
    execute_process(COMMAND ${ULNA_DEBIAN_PYTHON3} -c "import h5py, numpy" RESULT_VARIABLE ULNA_H5PY_OK OUTPUT_QUIET ERROR_QUIET)
  endif()
  if(ULNA_DEBIAN_PYTHON3 AND ULNA_H5PY_OK EQUAL 0)
    add_test(NAME episode_h5py COMMAND ${ULNA_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/episode/test_episode.py
             $<TARGET_FILE:ulna_cli> ${PROJECT_SOURCE_DIR}/models)
    # its SIGKILL part runs in real time: alone, so that the 2 cores are its
    set_tests_properties(episode_h5py PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS slow)
    # invalid episodes made with h5py, through every command that reads one
    add_test(NAME episode_files_h5py COMMAND ${ULNA_DEBIAN_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/episode/test_episode_files.py
             $<TARGET_FILE:ulna_cli>)
    set_tests_properties(episode_files_h5py PROPERTIES TIMEOUT 300 LABELS slow)
  else()
    ulna_missing("Debian's python3 with h5py and numpy not found (apt-get install python3-h5py); episodes are not "
                 "checked by an independent reader")
  endif()
  if(TARGET ulna_viewer AND NODE_PROGRAM AND EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/playwright-core)
    add_test(NAME episode_view_browser
      COMMAND ${NODE_PROGRAM} ${PROJECT_SOURCE_DIR}/web/test/episode.test.mjs $<TARGET_FILE:ulna_cli>
              ${PROJECT_SOURCE_DIR}/models ${PROJECT_BINARY_DIR}/test-artifacts
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web)
    set_tests_properties(episode_view_browser PROPERTIES TIMEOUT 180 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE LABELS browser)
  endif()
  ulna_test(test_episode SOURCES episode/test_episode.cpp LIBS ulna_teleop ulna_allocation_counter COST 10)
  target_include_directories(test_episode PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(test_episode PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models" EIGEN_RUNTIME_NO_MALLOC)
endif()

# Every example of README.md's Quick start and of every --help, run as written (tests/docs/run_examples.py)
find_package(Python3 COMPONENTS Interpreter QUIET)
if(TARGET ulna_cli AND Python3_Interpreter_FOUND)
  add_test(NAME docs_examples COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/docs/run_examples.py
           $<TARGET_FILE:ulna_cli> ${PROJECT_SOURCE_DIR})
  # the longest test (about 160 s): started first in its label, beside the others (COST orders ctest)
  set_tests_properties(docs_examples PROPERTIES TIMEOUT 600 LABELS slow COST 10000)
endif()

if(TARGET ulna_viewer)
  ulna_test(test_viewer_server SOURCES viewer/test_viewer_server.cpp LIBS ulna_viewer COST 10)
  ulna_test(test_viewer_tls SOURCES viewer/test_viewer_tls.cpp LIBS ulna_viewer COST 10)
  ulna_test(test_qr_text SOURCES viewer/test_qr_text.cpp LIBS ulna_viewer)
endif()

# Unitree's interface across two DDS implementations: a robot written with Cyclone DDS's C API
# (types from the same IDL by Cyclone's idlc) against ulna on Fast DDS
if(TARGET ulna_unitree)
  # the safety of driving a real robot, on a fake clock (no DDS traffic)
  ulna_test(test_unitree_supervisor SOURCES unitree/test_unitree_supervisor.cpp LIBS ulna_unitree ulna_sim)
  target_compile_definitions(test_unitree_supervisor PRIVATE ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
  # the Dex3's state layout and its pressure arrays as touch sensors (no DDS traffic)
  ulna_test(test_unitree_dex3 SOURCES unitree/test_unitree_dex3.cpp LIBS ulna_unitree)
  # the simulated robot's own controller and rt/arm_sdk, on a fake clock
  ulna_test(test_unitree_onboard SOURCES unitree/test_unitree_onboard.cpp LIBS ulna_unitree)
  find_package(CycloneDDS QUIET)
  find_program(ULNA_IDLC idlc)
  if(CycloneDDS_FOUND AND ULNA_IDLC AND ULNA_SLOW_TESTS)
    enable_language(C)
    set(ULNA_CYCLONE_OUT ${CMAKE_CURRENT_BINARY_DIR}/cyclone_gen)
    file(MAKE_DIRECTORY ${ULNA_CYCLONE_OUT})
    foreach(family hg go)
      add_custom_command(
        OUTPUT ${ULNA_CYCLONE_OUT}/unitree_${family}.c ${ULNA_CYCLONE_OUT}/unitree_${family}.h
        COMMAND ${ULNA_IDLC} -Wno-implicit-extensibility -o ${ULNA_CYCLONE_OUT} ${PROJECT_SOURCE_DIR}/idl/unitree_${family}.idl
        DEPENDS ${PROJECT_SOURCE_DIR}/idl/unitree_${family}.idl
        COMMENT "idlc (Cyclone DDS): idl/unitree_${family}.idl"
        VERBATIM)
      set_source_files_properties(${ULNA_CYCLONE_OUT}/unitree_${family}.c PROPERTIES COMPILE_OPTIONS "-w")
    endforeach()
    add_executable(ulna_cyclone_robot unitree/cyclone_robot.c ${ULNA_CYCLONE_OUT}/unitree_hg.c)
    add_executable(ulna_cyclone_client unitree/cyclone_client.c ${ULNA_CYCLONE_OUT}/unitree_hg.c)
    # a G1 (hg) and an H1 (go) in MuJoCo behind Unitree's interface, on Cyclone DDS (C APIs of both)
    add_executable(ulna_cyclone_g1 unitree/cyclone_humanoid.c ${ULNA_CYCLONE_OUT}/unitree_hg.c)
    add_executable(ulna_cyclone_h1 unitree/cyclone_humanoid.c ${ULNA_CYCLONE_OUT}/unitree_go.c ${ULNA_CYCLONE_OUT}/unitree_hg.h)
    target_compile_definitions(ulna_cyclone_h1 PRIVATE ULNA_UNITREE_GO)
    foreach(t ulna_cyclone_g1 ulna_cyclone_h1)
      target_link_libraries(${t} PRIVATE mujoco::mujoco m)
    endforeach()
    foreach(t ulna_cyclone_robot ulna_cyclone_client ulna_cyclone_g1 ulna_cyclone_h1)
      target_include_directories(${t} PRIVATE ${ULNA_CYCLONE_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/unitree)
      target_link_libraries(${t} PRIVATE CycloneDDS::ddsc)
    endforeach()
    # stop signals on a Unitree run (docs/teleoperation.md, "How a run ends"): as serial as the wire tests
    add_executable(test_unitree_signals unitree/test_unitree_signals.cpp)
    target_link_libraries(test_unitree_signals PRIVATE ulna_sim nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
    target_include_directories(test_unitree_signals PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
    gtest_discover_tests(test_unitree_signals DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS dds)
    target_compile_definitions(test_unitree_signals PRIVATE ULNA_CYCLONE_G1="$<TARGET_FILE:ulna_cyclone_g1>"
      ULNA_CLI="$<TARGET_FILE:ulna_cli>" ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
    add_dependencies(test_unitree_signals ulna_cyclone_g1 ulna_cli)
    # real-time processes on two DDS: alone, so that the 2 cores are theirs
    add_executable(test_unitree_wire unitree/test_unitree_wire.cpp)
    target_link_libraries(test_unitree_wire PRIVATE ulna_unitree ulna_dds ulna_sim nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
    target_include_directories(test_unitree_wire PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    gtest_discover_tests(test_unitree_wire DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS dds)
    target_compile_definitions(test_unitree_wire PRIVATE ULNA_CYCLONE_ROBOT="$<TARGET_FILE:ulna_cyclone_robot>"
      ULNA_CYCLONE_CLIENT="$<TARGET_FILE:ulna_cyclone_client>" ULNA_CYCLONE_G1="$<TARGET_FILE:ulna_cyclone_g1>"
      ULNA_CYCLONE_H1="$<TARGET_FILE:ulna_cyclone_h1>"
      ULNA_CLI="$<TARGET_FILE:ulna_cli>"
      ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
    add_dependencies(test_unitree_wire ulna_cyclone_robot ulna_cyclone_client ulna_cyclone_g1 ulna_cyclone_h1 ulna_cli)
    target_link_libraries(ulna_cyclone_client PRIVATE m)
    # ulna's simulated G1 and H1 serving rt/arm_sdk, driven by a Cyclone client and by ulna run
    add_executable(test_unitree_sim_arm_sdk unitree/test_unitree_sim_arm_sdk.cpp)
    target_link_libraries(test_unitree_sim_arm_sdk PRIVATE nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
    target_include_directories(test_unitree_sim_arm_sdk PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    gtest_discover_tests(test_unitree_sim_arm_sdk DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS dds)
    target_compile_definitions(test_unitree_sim_arm_sdk PRIVATE ULNA_CYCLONE_CLIENT="$<TARGET_FILE:ulna_cyclone_client>"
      ULNA_CLI="$<TARGET_FILE:ulna_cli>" ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
    add_dependencies(test_unitree_sim_arm_sdk ulna_cyclone_client ulna_cli)
    # Unitree's motion switcher (its request/response API, idl/unitree_api.idl) faked with Cyclone
    # DDS; `ulna run --unitree-channel lowcmd` and `ulna unitree check` against it (serial, real time)
    add_custom_command(
      OUTPUT ${ULNA_CYCLONE_OUT}/unitree_api.c ${ULNA_CYCLONE_OUT}/unitree_api.h
      COMMAND ${ULNA_IDLC} -Wno-implicit-extensibility -o ${ULNA_CYCLONE_OUT} ${PROJECT_SOURCE_DIR}/idl/unitree_api.idl
      DEPENDS ${PROJECT_SOURCE_DIR}/idl/unitree_api.idl
      COMMENT "idlc (Cyclone DDS): idl/unitree_api.idl"
      VERBATIM)
    set_source_files_properties(${ULNA_CYCLONE_OUT}/unitree_api.c PROPERTIES COMPILE_OPTIONS "-w")
    add_executable(ulna_cyclone_motion_switcher unitree/cyclone_motion_switcher.c ${ULNA_CYCLONE_OUT}/unitree_api.c)
    target_include_directories(ulna_cyclone_motion_switcher PRIVATE ${ULNA_CYCLONE_OUT} ${CMAKE_CURRENT_SOURCE_DIR}/unitree)
    target_link_libraries(ulna_cyclone_motion_switcher PRIVATE CycloneDDS::ddsc)
    target_compile_definitions(test_unitree_wire PRIVATE ULNA_CYCLONE_SWITCHER="$<TARGET_FILE:ulna_cyclone_motion_switcher>")
    add_dependencies(test_unitree_wire ulna_cyclone_motion_switcher)
    add_executable(test_unitree_motion_switcher unitree/test_unitree_motion_switcher.cpp)
    target_link_libraries(test_unitree_motion_switcher PRIVATE ulna_unitree ulna_dds nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
    target_include_directories(test_unitree_motion_switcher PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    gtest_discover_tests(test_unitree_motion_switcher DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS dds)
    target_compile_definitions(test_unitree_motion_switcher PRIVATE ULNA_CYCLONE_SWITCHER="$<TARGET_FILE:ulna_cyclone_motion_switcher>"
      ULNA_CYCLONE_G1="$<TARGET_FILE:ulna_cyclone_g1>" ULNA_CYCLONE_H1="$<TARGET_FILE:ulna_cyclone_h1>" ULNA_CLI="$<TARGET_FILE:ulna_cli>"
      ULNA_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
    add_dependencies(test_unitree_motion_switcher ulna_cyclone_motion_switcher ulna_cyclone_g1 ulna_cyclone_h1 ulna_cli)
  elseif(ULNA_SLOW_TESTS)
    ulna_missing("Cyclone DDS 0.10 (cyclonedds-dev, cyclonedds-tools) not found; Unitree's interface is not tested "
                 "against the DDS its robots use")
  endif()
endif()

if(TARGET ulna_dds)
  ulna_test(test_command_auth SOURCES dds/test_command_auth.cpp LIBS ulna_dds)
  ulna_test(test_dds_loopback SOURCES dds/test_dds_loopback.cpp LIBS ulna_dds)
  if(TARGET ulna_cli AND TARGET ulna_sim)
    ulna_test(test_robot_node SOURCES dds/test_robot_node.cpp LIBS ulna_dds nlohmann_json::nlohmann_json LABEL cli)
    ulna_test(test_writer_watch SOURCES dds/test_writer_watch.cpp LIBS ulna)
    target_include_directories(test_writer_watch PRIVATE ${PROJECT_SOURCE_DIR}/src)
    target_compile_definitions(test_robot_node PRIVATE ULNA_CLI="$<TARGET_FILE:ulna_cli>")
    add_dependencies(test_robot_node ulna_cli)
    ulna_test(test_geometry_node SOURCES dds/test_geometry_node.cpp LIBS ulna_dds ulna_sim ulna_nodes nlohmann_json::nlohmann_json LABEL cli)
    target_compile_definitions(test_geometry_node PRIVATE ULNA_CLI="$<TARGET_FILE:ulna_cli>")
    add_dependencies(test_geometry_node ulna_cli)
  endif()
  if(TARGET ulna_cli AND TARGET ulna_sim AND ULNA_SLOW_TESTS)
    # four real-time nodes per run: serial, so that they do not share the 2 cores with other tests
    add_executable(test_four_nodes dds/test_four_nodes.cpp)
    target_link_libraries(test_four_nodes PRIVATE ulna_teleop ulna_io ulna_episode GTest::gtest GTest::gtest_main)
    target_include_directories(test_four_nodes PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
    target_compile_definitions(test_four_nodes PRIVATE ULNA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                       ULNA_BUILD_DIR="${PROJECT_BINARY_DIR}")
    add_dependencies(test_four_nodes ulna_cli ulna_linkem)
    gtest_discover_tests(test_four_nodes DISCOVERY_TIMEOUT 60
                         PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]" LABELS dds)
  endif()
endif()
