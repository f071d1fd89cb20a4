# kf-gnss-ins, kf's second flagship: a loosely coupled GNSS/INS on the real recordings of
# data/gnss-imu/ (docs/gnss-ins.md). Header-only model, included as "gnss_ins/<room>/<header>.hpp"
# (README.md maps the rooms).
add_library(kf_gnss_ins INTERFACE)
target_include_directories(kf_gnss_ins INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(kf_gnss_ins INTERFACE kf::kf)

# The pass of each filter, compiled once in its own translation unit (runs/run_filter.hpp), so
# that the four build in parallel; the app, gnss_ins_test and the benchmark link them.
add_library(kf_gnss_ins_runs STATIC runs/run_ekf.cpp runs/run_ukf.cpp runs/run_sr_ekf.cpp
                                    runs/run_sr_ukf.cpp)
target_link_libraries(kf_gnss_ins_runs PUBLIC kf_gnss_ins PRIVATE kf_warnings)
# The 21-error passes with the sensors' scale factors (--scale-factors) double the four units'
# compile time, and on these recordings they do not help (docs/gnss-ins.md): off by default.
option(KF_GNSS_INS_SCALE_FACTORS "Build kf-gnss-ins's passes with scale factors (--scale-factors)" OFF)
target_compile_definitions(kf_gnss_ins_runs PRIVATE
                           KF_GNSS_INS_SCALE_FACTORS=$<BOOL:${KF_GNSS_INS_SCALE_FACTORS}>)

find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3.10 CONFIG REQUIRED)
find_package(Threads REQUIRED)
add_executable(kf-gnss-ins app/main.cpp)
target_link_libraries(kf-gnss-ins PRIVATE kf_gnss_ins_runs kf_warnings CLI11::CLI11
                                          nlohmann_json::nlohmann_json Threads::Threads)
# The recordings live in the source tree (data/gnss-imu/, with their licence).
target_compile_definitions(kf-gnss-ins PRIVATE KF_GNSS_DATA_DIR="${PROJECT_SOURCE_DIR}/data/gnss-imu")

if(KF_BUILD_TESTS)
  # The app end to end on a 60 s slice of the drive (the four filters agree, summary.json has
  # its keys, the .pos files parse), and its refusals (bad options, malformed files, an existing
  # folder): nothing is written on an error.
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  set(app_test ${CMAKE_CURRENT_SOURCE_DIR}/app/app_test.py)
  foreach(mode errors e2e)
    add_test(NAME gnss_ins.app_${mode}
             COMMAND Python3::Interpreter ${app_test} ${mode} $<TARGET_FILE:kf-gnss-ins>
                     ${PROJECT_SOURCE_DIR}/data/gnss-imu)
  endforeach()
  set_tests_properties(gnss_ins.app_errors gnss_ins.app_e2e PROPERTIES LABELS example TIMEOUT 600)
endif()
