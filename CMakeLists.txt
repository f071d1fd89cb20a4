# kf: header-only C++20 Kalman filtering on Eigen.
cmake_minimum_required(VERSION 3.23)  # FILE_SET HEADERS; Debian 12 ships 3.25
project(kf VERSION 0.1.0 DESCRIPTION "Header-only C++20 Kalman filters on Eigen" LANGUAGES CXX)

option(KF_BUILD_TESTS "Build kf's tests" ${PROJECT_IS_TOP_LEVEL})
option(KF_BUILD_LIBRARY_TESTS
       "With KF_BUILD_TESTS: the library's own test areas too (off: only the apps' tests, the soak, compile-fail and consumers)"
       ON)
option(KF_BUILD_EXAMPLES "Build kf's examples (the hydrofoil app among them)" ${PROJECT_IS_TOP_LEVEL})
option(KF_BUILD_BENCHMARKS "Build kf's benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(KF_INSTALL "Generate kf's install rules" ${PROJECT_IS_TOP_LEVEL})
option(KF_BUILD_SOAK "Build the soak test (hours of hydrofoil cruise; needs the examples)" ON)
option(KF_BUILD_DOCS "Build kf's API reference (target kf_api_docs, test api_docs.doxygen; needs doxygen)" ${PROJECT_IS_TOP_LEVEL})
option(KF_BUILD_FUZZERS "Build kf's libFuzzer targets (clang only; docs/fuzzing.md)" OFF)

if(KF_BUILD_FUZZERS AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "KF_BUILD_FUZZERS needs clang++ (libFuzzer is part of clang), not "
                      "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER}: configure with "
                      "-DCMAKE_CXX_COMPILER=clang++, or use `cmake --preset fuzz` or ./scripts/fuzz")
endif()

# A parent project may already provide Eigen (for instance through its own find_package).
if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
endif()

file(GLOB_RECURSE kf_headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/kf/*.hpp)

add_library(kf INTERFACE)
add_library(kf::kf ALIAS kf)
target_compile_features(kf INTERFACE cxx_std_20)
target_link_libraries(kf INTERFACE Eigen3::Eigen)
target_sources(kf INTERFACE FILE_SET HEADERS BASE_DIRS ${PROJECT_SOURCE_DIR}/include FILES ${kf_headers})

if(KF_INSTALL)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  set(kf_cmake_dir ${CMAKE_INSTALL_DATADIR}/cmake/kf)
  install(TARGETS kf EXPORT kf-targets FILE_SET HEADERS)
  install(EXPORT kf-targets NAMESPACE kf:: DESTINATION ${kf_cmake_dir})
  configure_package_config_file(cmake/kf-config.cmake.in ${PROJECT_BINARY_DIR}/kf-config.cmake
                                INSTALL_DESTINATION ${kf_cmake_dir})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/kf-config-version.cmake
                                   COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
  configure_file(cmake/kf.pc.in ${PROJECT_BINARY_DIR}/kf.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/kf-config.cmake ${PROJECT_BINARY_DIR}/kf-config-version.cmake
          DESTINATION ${kf_cmake_dir})
  install(FILES ${PROJECT_BINARY_DIR}/kf.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)
  include(cmake/package.cmake)
endif()

if(KF_BUILD_TESTS OR KF_BUILD_EXAMPLES OR KF_BUILD_BENCHMARKS OR KF_BUILD_FUZZERS)
  # Warnings for kf's own programs only: never on the exported target, so users choose theirs.
  add_library(kf_warnings INTERFACE)
  target_compile_options(kf_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Werror)
  # kf/simd.hpp needs xsimd (Debian's header-only libxsimd-dev); kf::kf does not, so only kf's
  # programs that batch link kf_xsimd. Its headers alone are used: bookworm's xsimdConfig.cmake
  # makes its target link a library `xtl` that nothing provides.
  find_path(KF_XSIMD_INCLUDE_DIR xsimd/xsimd.hpp REQUIRED DOC "xsimd's headers (libxsimd-dev)")
  add_library(kf_xsimd INTERFACE)
  target_include_directories(kf_xsimd SYSTEM INTERFACE ${KF_XSIMD_INCLUDE_DIR})
endif()

if(KF_BUILD_TESTS)
  enable_testing()
endif()
if(KF_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(KF_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(KF_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(KF_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(KF_BUILD_DOCS)
  add_subdirectory(docs)
endif()
