add_executable(ulna_bench bench_ik.cpp)
target_link_libraries(ulna_bench PRIVATE ulna benchmark::benchmark_main)
if(TARGET ulna_peers)
  target_link_libraries(ulna_bench PRIVATE ulna_peers)
  target_compile_definitions(ulna_bench PRIVATE ULNA_HAVE_KDL=1)
endif()

if(TARGET ulna_dds)
  add_executable(ulna_bench_dds bench_dds.cpp)
  target_link_libraries(ulna_bench_dds PRIVATE ulna_dds)
endif()
if(TARGET ulna_bench_dds AND ULNA_BUILD_TESTS)
  # the cross-process latency benchmark works end to end (no timing asserted: it must get
  # every reply of 200 and print its JSON)
  add_test(NAME bench_dds_smoke COMMAND ulna_bench_dds 200)
  set_tests_properties(bench_dds_smoke PROPERTIES TIMEOUT 120
    PASS_REGULAR_EXPRESSION "\"samples\": 200, \"lost\": 0,")
endif()
