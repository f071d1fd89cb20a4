# kf's tests: doctest executables (one per area, sharing one compiled main), compile-fail checks
# and the three ways a user consumes kf (find_package, add_subdirectory, pkg-config).
find_package(doctest 2.4 REQUIRED)
include(doctest)

# doctest's main, compiled once for every test executable.
add_library(kf_test_main OBJECT main.cpp)
target_link_libraries(kf_test_main PUBLIC kf::kf doctest::doctest kf_warnings)
target_include_directories(kf_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# kf_add_test(<name> <sources>...): a doctest executable, one CTest entry per test case.
function(kf_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE kf_test_main)
  doctest_discover_tests(${name} TEST_PREFIX "${name}: " PROPERTIES LABELS unit)
endfunction()

# The library's own test areas, one executable per area: <area>_test.cpp. Each is a translation
# unit of Eigen templates, costly to compile on two cores, so each instantiates what it tests.
# KF_BUILD_LIBRARY_TESTS=OFF leaves them out (the `release-apps` preset: the README's
# ./scripts/test runs them once, under the sanitizers, and builds the rest in Release).
if(KF_BUILD_LIBRARY_TESTS)
  # The shared test systems (support/linear_models*.cpp), compiled once as a static library: the
  # linker takes its object only into a test that uses one of its systems. That keeps it out of
  # the heap-accounting tests, whose Eigen is configured differently
  # (support/heap_accounting.hpp): linked together, the linker would keep one copy of Eigen's
  # inline allocator, possibly the one without the allocation check.
  add_library(kf_test_systems STATIC support/linear_models.cpp support/linear_models_large.cpp)
  target_link_libraries(kf_test_systems PUBLIC kf::kf kf_warnings)
  target_include_directories(kf_test_systems PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

  file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
  list(REMOVE_ITEM test_sources ${CMAKE_CURRENT_SOURCE_DIR}/hydrofoil_test.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/gnss_ins_test.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/gnss_ins_data_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/no_heap_test.cpp)
  foreach(source ${test_sources})
    get_filename_component(name ${source} NAME_WE)
    kf_add_test(${name} ${source})
    target_link_libraries(${name} PRIVATE kf_test_systems)
  endforeach()

  # An area whose filters run at several sizes or in both scalars is one executable of several
  # units, <area>_<part>.cpp beside <area>_test.cpp: g++'s compile time grows faster than
  # linearly with the Eigen types one unit instantiates (filters_exact_test's four sizes in one
  # unit took twice as long as in three), and the units build in parallel. clang++'s time does
  # not, so the sanitizer preset joins each area's units again (CMAKE_UNITY_BUILD;
  # docs/building.md).
  target_sources(filters_exact_test PRIVATE filters_exact_n6.cpp filters_exact_n13.cpp)
  target_sources(unscented_test PRIVATE unscented_stacked.cpp unscented_sr_ukf.cpp
                                        unscented_robustness.cpp)
  target_link_libraries(unscented_test PRIVATE kf_xsimd)  # kf/simd.hpp's batched f
  # The bad-input matrix test compares its outcomes with the tables of docs/robustness.md; its
  # float table is a second unit.
  target_sources(filters_robustness_test PRIVATE filters_robustness_float.cpp)
  target_compile_definitions(filters_robustness_test PRIVATE KF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

  # kf/consistency.hpp needs Boost.Math's headers; kf::kf itself does not depend on Boost, so
  # only the tests that use the analysis tools link it.
  find_package(Boost 1.74 REQUIRED)
  foreach(name analysis_test manifold_test)
    if(TARGET ${name})
      target_link_libraries(${name} PRIVATE Boost::headers)
    endif()
  endforeach()
endif()

# No heap in predict and update is a claim about the code a user ships, so no_heap_test is built
# with the optimised stage of ./scripts/test, not the sanitizer one (which, counting allocations
# through ASan's allocator, checked nothing more and cost its largest unit but one).
if(NOT CMAKE_BUILD_TYPE STREQUAL "Sanitize")
  kf_add_test(no_heap_test no_heap_test.cpp)
endif()

# The hydrofoil model's tests need its headers (examples/hydrofoil), so they exist with the examples.
if(TARGET kf_hydrofoil AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hydrofoil_test.cpp)
  kf_add_test(hydrofoil_test hydrofoil_test.cpp)
  target_link_libraries(hydrofoil_test PRIVATE kf_hydrofoil_runs)
endif()

# The GNSS/INS's tests (its mechanisation, aiding and run; its file readers on the recordings of
# data/gnss-imu/) need its headers (examples/gnss_ins), so they exist with the examples.
if(TARGET kf_gnss_ins AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/gnss_ins_test.cpp)
  kf_add_test(gnss_ins_test gnss_ins_test.cpp gnss_ins_data_test.cpp)
  target_link_libraries(gnss_ins_test PRIVATE kf_gnss_ins)
  target_compile_definitions(gnss_ins_test PRIVATE KF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The soak (docs/soak.md): hours of hydrofoil cruise per filter, in double and in float, labelled
# `soak` (not `unit`). KF_SOAK_HOURS sets the length (scripts/soak runs 24 h); the default is 2 h
# in optimised builds and 0.1 h in the others (ASan -O1 runs the filters ~15 times slower). The
# sanitizer preset does not build it (KF_BUILD_SOAK=OFF): a tenth of an hour said little about a
# long run and cost CI two minutes. What it alone ran under the sanitizers was the hydrofoil's
# float model; the filters in float stay sanitized in filters_consistency_test and
# unscented_test (unscented_robustness.cpp).
if(KF_BUILD_SOAK
   AND TARGET kf_hydrofoil
   AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.cpp)
  # Two units (the filters in double; in float), which build in parallel: support/soak.hpp.
  add_executable(soak_test soak_test.cpp soak_float.cpp)
  target_link_libraries(soak_test PRIVATE kf_test_main kf_hydrofoil)
  target_compile_definitions(
    soak_test PRIVATE KF_SOAK_DEFAULT_HOURS=$<IF:$<CONFIG:Release,RelWithDebInfo,MinSizeRel>,2,0.1>)
  doctest_discover_tests(soak_test TEST_PREFIX "soak_test: " PROPERTIES LABELS soak TIMEOUT 900)
endif()

add_subdirectory(compile_fail)
add_subdirectory(consumers)
