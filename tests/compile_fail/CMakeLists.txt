# Compile-fail tests: each file here is a model mistake that must NOT compile, and must fail with
# the message kf promises (its first line: `// expect: <regular expression>`) and no other error.
# The targets are EXCLUDE_FROM_ALL; CTest builds each one through check.cmake, which passes only
# if the build fails with the message and with exactly one `error:` line (or the count a case
# declares for a compiler that adds one of its own).
file(GLOB cases CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source ${cases})
  get_filename_component(name ${source} NAME_WE)
  file(STRINGS ${source} expect_line LIMIT_COUNT 1 REGEX "^// expect: ")
  if(NOT expect_line)
    message(FATAL_ERROR "${source}: the first line must be `// expect: <regex>`")
  endif()
  add_executable(cf_${name} EXCLUDE_FROM_ALL ${source})
  target_link_libraries(cf_${name} PRIVATE kf::kf)
  add_test(NAME compile_fail.${name}
           COMMAND ${CMAKE_COMMAND} -DSOURCE=${source} -DBUILD_DIR=${CMAKE_BINARY_DIR}
                   -DTARGET=cf_${name} -DCOMPILER_ID=${CMAKE_CXX_COMPILER_ID}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check.cmake)
  set_tests_properties(compile_fail.${name} PROPERTIES LABELS compile_fail)
endforeach()
