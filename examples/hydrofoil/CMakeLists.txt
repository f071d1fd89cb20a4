# The hydrofoil AHRS/INS aided by GNSS (spec: docs/spec/hydrofoil-ahrs.md): header-only model,
# included as "hydrofoil/<room>/<header>.hpp" (README.md maps the rooms).
# The model's f runs over SIMD lanes for the unscented filters (kf/simd.hpp, xsimd: kf_xsimd).
add_library(kf_hydrofoil INTERFACE)
target_include_directories(kf_hydrofoil INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(kf_hydrofoil INTERFACE kf::kf kf_xsimd)

# What the app compiles once, in translation units that build in parallel and none of which needs
# the memory of the app as one unit: the run of each filter (runs/run_filter.hpp), one unit per
# filter; the article filter's propagation with the error model's Van Loan, shared by its run and
# the error budget (article/article_filter.cpp), and its updates (article/article_updates.cpp);
# the error budget (runs/budget.cpp). The app, hydrofoil_test and scenario_bench link them.
add_library(
  kf_hydrofoil_runs STATIC
  article/article_filter.cpp article/article_updates.cpp runs/run_article.cpp runs/run_ekf.cpp
  runs/run_ukf.cpp runs/run_sr_ekf.cpp runs/run_sr_ukf.cpp runs/budget.cpp)
target_link_libraries(kf_hydrofoil_runs PUBLIC kf_hydrofoil PRIVATE kf_warnings)

# kf-hydrofoil, the app of spec Part C: CLI11 and nlohmann-json are Debian's header-only packages
# (libcli11-dev installs CLI11Config.cmake with the target CLI11::CLI11).
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3.10 CONFIG REQUIRED)
find_package(Threads REQUIRED)
add_executable(kf-hydrofoil app/main.cpp)
target_link_libraries(kf-hydrofoil PRIVATE kf_hydrofoil_runs kf_warnings CLI11::CLI11
                                           nlohmann_json::nlohmann_json Threads::Threads)

if(KF_BUILD_TESTS)
  # The app's command line: every bad input exits 2 with one message and writes nothing; a short
  # Monte Carlo writes the Part C keys, and its result does not depend on the thread count; the
  # same Monte Carlo (and a sweep) split into shards and merged writes the single run's files;
  # GNSS outages and a position jump: the filters coast and recover, the NIS gate rejects the
  # jump, and summary.json counts the updates.
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  set(app_test ${CMAKE_CURRENT_SOURCE_DIR}/app/app_test.py)
  add_test(NAME hydrofoil.app_errors COMMAND Python3::Interpreter ${app_test} errors
                                             $<TARGET_FILE:kf-hydrofoil>)
  add_test(NAME hydrofoil.app_end_to_end COMMAND Python3::Interpreter ${app_test} e2e
                                                 $<TARGET_FILE:kf-hydrofoil>)
  add_test(NAME hydrofoil.app_shards COMMAND Python3::Interpreter ${app_test} shards
                                             $<TARGET_FILE:kf-hydrofoil>)
  add_test(NAME hydrofoil.app_faults COMMAND Python3::Interpreter ${app_test} faults
                                             $<TARGET_FILE:kf-hydrofoil>)
  set_tests_properties(hydrofoil.app_errors hydrofoil.app_end_to_end hydrofoil.app_shards
                       hydrofoil.app_faults PROPERTIES LABELS example TIMEOUT 600)
endif()
