find_package(CLI11 REQUIRED)

# the CLI's benchmarks (bench/cli/): ulna against its peers, measured in one run
add_library(ulna_cli_bench STATIC ${PROJECT_SOURCE_DIR}/bench/cli/bench_ik.cpp)
target_include_directories(ulna_cli_bench PUBLIC ${PROJECT_SOURCE_DIR}/bench/cli)
target_link_libraries(ulna_cli_bench PUBLIC ulna nlohmann_json::nlohmann_json)
if(TARGET ulna_sim)
  target_sources(ulna_cli_bench PRIVATE ${PROJECT_SOURCE_DIR}/bench/cli/bench_geometry.cpp
                 ${PROJECT_SOURCE_DIR}/bench/cli/bench_sim.cpp ${PROJECT_SOURCE_DIR}/bench/cli/bench_cycle.cpp
                 ${PROJECT_SOURCE_DIR}/bench/cli/bench_chain.cpp)
  target_link_libraries(ulna_cli_bench PUBLIC ulna_sim ulna_teleop)
endif()
if(TARGET ulna_fcl_peer)
  target_link_libraries(ulna_cli_bench PUBLIC ulna_fcl_peer)
  target_compile_definitions(ulna_cli_bench PRIVATE ULNA_HAVE_FCL=1)
endif()
if(TARGET ulna_peers)
  target_link_libraries(ulna_cli_bench PUBLIC ulna_peers)
  target_compile_definitions(ulna_cli_bench PRIVATE ULNA_HAVE_KDL=1)
endif()

# what both programs share: the parse, the errors, the exit code (cli_main.hpp)
add_library(ulna_cli_main STATIC cli_main.cpp)
target_link_libraries(ulna_cli_main PUBLIC ulna_io CLI11::CLI11)

add_executable(ulna_cli
  main.cpp
  cmd_kinematics.cpp
  cmd_bench_program.cpp
  cmd_glove.cpp
)
set_target_properties(ulna_cli PROPERTIES OUTPUT_NAME ulna RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_link_libraries(ulna_cli PRIVATE ulna ulna_io ulna_cli_main)
if(TARGET ulna_sim)
  target_sources(ulna_cli PRIVATE cmd_sim.cpp cmd_geometry.cpp cmd_run.cpp cmd_run_options.cpp cmd_report.cpp cmd_operator.cpp
                 cmd_chain.cpp cmd_episode.cpp)
  target_link_libraries(ulna_cli PRIVATE ulna_sim ulna_teleop ulna_programs)
  target_compile_definitions(ulna_cli PRIVATE ULNA_HAVE_SIM=1)
endif()
if(TARGET ulna_sim AND TARGET ulna_dds)
  target_sources(ulna_cli PRIVATE cmd_node.cpp node_teleop.cpp cmd_unitree.cpp)
  target_link_libraries(ulna_cli PRIVATE ulna_dds ulna_unitree)
endif()

# `ulna bench`: the program ulna-bench, beside ulna (which runs it for `ulna bench ...`), so
# that ulna links no benchmark peer (KDL, FCL, Google Benchmark's)
add_executable(ulna_bench_cli bench_main.cpp cmd_bench.cpp)
set_target_properties(ulna_bench_cli PROPERTIES OUTPUT_NAME ulna-bench RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_link_libraries(ulna_bench_cli PRIVATE ulna ulna_io ulna_cli_bench ulna_cli_main)
if(TARGET ulna_sim)
  target_link_libraries(ulna_bench_cli PRIVATE ulna_sim)
  target_compile_definitions(ulna_bench_cli PRIVATE ULNA_HAVE_SIM=1)
endif()
add_dependencies(ulna_cli ulna_bench_cli)  # `ulna bench` finds it built
install(TARGETS ulna_cli ulna_bench_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
