# Benchmark programs (not tests: nothing in ctest times anything; `phongrt_bench --smoke` only checks
# that every measurement still runs).
add_library(phongrt_bench_scenes STATIC bench_scenes.cpp ceiling.cpp)
target_link_libraries(phongrt_bench_scenes PUBLIC phongrt_lib PRIVATE phongrt_warnings embree TBB::tbb)

# The suite: procedural scenes, render vs. bare-Embree ceiling, scaling, memory.
add_executable(phongrt_bench phongrt_bench.cpp)
target_link_libraries(phongrt_bench PRIVATE phongrt_bench_scenes phongrt_warnings CLI11::CLI11 fmt::fmt TBB::tbb)
# The real models whose glTF loading is timed (skipped when the folder is absent).
target_compile_definitions(phongrt_bench PRIVATE PHONGRT_SHARED_SCENES="${PROJECT_SOURCE_DIR}/../shared/scenes")

# Micro-benchmarks of the hot functions (Google Benchmark).
add_executable(phongrt_microbench bench_micro.cpp)
target_link_libraries(phongrt_microbench PRIVATE phongrt_lib phongrt_warnings benchmark::benchmark)

if(PHONGRT_BUILD_TESTS)
  add_test(NAME bench_smoke COMMAND phongrt_bench --smoke)
  add_test(NAME bench_smoke_antialiased COMMAND phongrt_bench --smoke --spp 4 --models "")
  add_test(NAME microbench_smoke COMMAND phongrt_microbench --benchmark_min_time=0.001)
endif()

# A sun study of N steps against N single renders (docs/shadow-studies.md).
add_executable(study_bench study_bench.cpp)
target_link_libraries(study_bench PRIVATE phongrt_bench_scenes phongrt_warnings CLI11::CLI11 fmt::fmt TBB::tbb)
if(PHONGRT_BUILD_TESTS)
  add_test(NAME study_bench_smoke COMMAND study_bench --smoke)
endif()

# A fixed workload for an instruction counter (bench/count_work.sh runs it under callgrind).
add_executable(count_work count_work.cpp)
target_link_libraries(count_work PRIVATE phongrt_bench_scenes phongrt_warnings CLI11::CLI11 fmt::fmt)
if(PHONGRT_BUILD_TESTS)
  add_test(NAME count_work_smoke COMMAND count_work --scene hall:2k --width 32 --height 16)
endif()
