# Runs one compile-fail case (cmake -P): builds its target and passes only when the build fails,
# its output holds what the case's `// expect: <regex>` lines expect (the first is kf's message;
# a size check adds one for the sizes, which g++ prints before the message), and the
# compiler reported exactly one error, that message: a second `error:` line would be a cascade
# from the same mistake (docs/compile-errors.md). A case whose compiler adds an error of its own
# after kf's says so on its second line: `// errors with <compiler id>: <n> (<why>)`.
# Inputs: -DSOURCE=<case.cpp> -DBUILD_DIR=<build tree> -DTARGET=<cf_name> -DCOMPILER_ID=<id>
file(STRINGS ${SOURCE} expect_lines REGEX "^// expect: ")
set(errors 1)
file(STRINGS ${SOURCE} count_line LIMIT_COUNT 1 REGEX "^// errors with ${COMPILER_ID}: [0-9]+")
if(count_line)
  string(REGEX REPLACE "^// errors with ${COMPILER_ID}: ([0-9]+).*" "\\1" errors "${count_line}")
endif()

execute_process(COMMAND ${CMAKE_COMMAND} --build ${BUILD_DIR} --target ${TARGET}
                OUTPUT_VARIABLE output ERROR_VARIABLE output RESULT_VARIABLE built)
if(built EQUAL 0)
  message(FATAL_ERROR "${TARGET} compiled, and must not:\n${output}")
endif()
foreach(expect_line IN LISTS expect_lines)
  string(REGEX REPLACE "^// expect: " "" expect "${expect_line}")
  if(NOT output MATCHES "${expect}")
    message(FATAL_ERROR "${TARGET}: the output lacks the expected `${expect}`:\n${output}")
  endif()
endforeach()
string(REGEX MATCHALL "error:" error_lines "${output}")
list(LENGTH error_lines found)
if(NOT found EQUAL errors)
  message(FATAL_ERROR "${TARGET}: ${found} errors, expected ${errors} (kf's message alone):\n${output}")
endif()
message(STATUS "${TARGET}: the expected message, and ${found} error(s) in all")
