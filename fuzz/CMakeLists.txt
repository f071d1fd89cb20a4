# kf's libFuzzer targets (docs/fuzzing.md): the four filters driven by arbitrary bytes, and
# kf-hydrofoil's command line. Clang only: -fsanitize=fuzzer links libFuzzer, which Debian ships in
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

foreach(target filters_fuzz options_fuzz)
  target_compile_options(${target} PRIVATE ${kf_fuzz_flags})
  target_link_options(${target} PRIVATE ${kf_fuzz_flags})
endforeach()
