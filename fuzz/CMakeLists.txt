# kf's libFuzzer targets (docs/fuzzing.md): the four filters driven by arbitrary bytes,
# kf-hydrofoil's command line, and kf-gnss-ins's readers of the recordings. Clang only: -fsanitize=fuzzer links libFuzzer, which Debian ships in
# libclang-rt-dev (scripts/common.sh installs it).
set(kf_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
                  -fno-omit-frame-pointer -g -O1)

add_executable(filters_fuzz filters_fuzz.cpp)
target_link_libraries(filters_fuzz PRIVATE kf::kf kf_warnings)

# The app's option parser is header-only (examples/hydrofoil/app/command_line.hpp, included as
# "hydrofoil/app/command_line.hpp"); only CLI11 is needed besides kf.
find_package(CLI11 CONFIG REQUIRED)
add_executable(options_fuzz options_fuzz.cpp)
target_include_directories(options_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(options_fuzz PRIVATE kf::kf kf_warnings CLI11::CLI11)

# kf-gnss-ins's readers of real recordings: header-only, the standard library alone.
add_executable(readers_fuzz readers_fuzz.cpp)
target_include_directories(readers_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(readers_fuzz PRIVATE kf::kf kf_warnings)  # kf::kf for its C++20

# kf-hydrofoil's merge on a shard folder of arbitrary files: the shard reader and the option
# parser, header-only (no run is made, so the example's compiled runs are not linked).
find_package(nlohmann_json 3.10 CONFIG REQUIRED)
add_executable(merge_fuzz merge_fuzz.cpp)
target_include_directories(merge_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(merge_fuzz PRIVATE kf::kf kf_warnings CLI11::CLI11
                                         nlohmann_json::nlohmann_json)

foreach(target filters_fuzz options_fuzz readers_fuzz merge_fuzz)
  target_compile_options(${target} PRIVATE ${kf_fuzz_flags})
  target_link_options(${target} PRIVATE ${kf_fuzz_flags})
endforeach()
