# kf's benchmarks (Google Benchmark). CTest runs each binary once as a smoke test: it must run;
# it is not timed. Speed is measured by ./scripts/bench, never by a test.
find_package(benchmark REQUIRED)
# CI's Release stage (preset release-apps) builds linear_bench at its smallest size and the
# flagships' 13 only (N = 6 and 30 are most of its compile time, 229 of the stage's 1 276 s of
# g++ jobs): the smoke test proves the code compiles and runs; ./scripts/bench builds every size.
option(KF_BENCHMARK_SMOKE "linear_bench at N = 2 and 13 only (a smoke build)" OFF)

# The hydrofoil benchmarks run the example's model (examples/hydrofoil), and gnss_ins_bench the
# GNSS/INS's passes (examples/gnss_ins), so they exist with the examples.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(source ${bench_sources})
  get_filename_component(name ${source} NAME_WE)
  if(name MATCHES "^(hydrofoil|scenario)_bench$" AND NOT TARGET kf_hydrofoil)
    continue()
  endif()
  if(name STREQUAL "gnss_ins_bench" AND NOT TARGET kf_gnss_ins_runs)
    continue()
  endif()
  add_executable(${name} ${source})
  # support/ (the duty-cycle harness and the hand-written baselines), light/ and linear/
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(name STREQUAL "linear_bench")  # one translation unit per filter (sr_ukf: two), in parallel
    target_sources(${name} PRIVATE linear/ekf.cpp linear/ukf.cpp linear/sr_ekf.cpp linear/sr_ukf.cpp
                                   linear/sr_ukf_large.cpp)
    if(KF_BENCHMARK_SMOKE)
      target_compile_definitions(${name} PRIVATE KF_BENCHMARK_SMOKE)
    endif()
  endif()
  target_link_libraries(${name} PRIVATE kf::kf kf_warnings benchmark::benchmark benchmark::benchmark_main)
  if(name MATCHES "^(hydrofoil|scenario)_bench$")
    target_link_libraries(${name} PRIVATE kf_hydrofoil_runs)  # scenario_bench: run_filter
  endif()
  if(name STREQUAL "gnss_ins_bench")  # the whole drive of data/gnss-imu/
    target_link_libraries(${name} PRIVATE kf_gnss_ins_runs)
    target_compile_definitions(${name} PRIVATE KF_GNSS_DATA_DIR="${PROJECT_SOURCE_DIR}/data/gnss-imu")
  endif()
  if(name STREQUAL "light_bench")  # light_ins_batched's f over SIMD lanes (kf/simd.hpp)
    target_link_libraries(${name} PRIVATE kf_xsimd)
  endif()
  if(name STREQUAL "manifold_bench")  # the quaternion AHRS of the tests
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  endif()
  if(KF_BUILD_TESTS)
    add_test(NAME benchmark_smoke.${name}
             COMMAND ${name} --benchmark_min_time=0.0001 --benchmark_filter=.)
    set_tests_properties(benchmark_smoke.${name} PROPERTIES LABELS benchmark_smoke)
  endif()
endforeach()
