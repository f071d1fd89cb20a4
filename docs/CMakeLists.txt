# kf's API reference (docs/api.md): Doxygen HTML from the public headers' own comments.
# `cmake --build <build> --target kf_api_docs` writes <build>/docs/api/html/index.html. CTest's
# api_docs.doxygen runs the same configuration, in which every warning is an error, so a public
# name without a comment fails the tests.
find_package(Doxygen COMPONENTS doxygen)  # no Graphviz: the configuration has HAVE_DOT = NO
if(NOT TARGET Doxygen::doxygen)
  message(STATUS "kf: the API reference (target kf_api_docs, test api_docs.doxygen) needs "
                 "Debian's doxygen package, which is not installed")
  return()
endif()

set(KF_API_INPUT_DIR ${PROJECT_SOURCE_DIR}/include/kf)
set(KF_API_OUTPUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/api)
configure_file(Doxyfile.in Doxyfile @ONLY)

# Not part of ALL. A custom target is always out of date, so it reruns Doxygen (about a second).
add_custom_target(kf_api_docs
  COMMAND Doxygen::doxygen ${CMAKE_CURRENT_BINARY_DIR}/Doxyfile
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  COMMENT "Doxygen: kf's API reference in ${KF_API_OUTPUT_DIR}/html"
  VERBATIM)

if(KF_BUILD_TESTS)
  # WARN_AS_ERROR = FAIL_ON_WARNINGS: Doxygen prints every warning and then exits non-zero.
  add_test(NAME api_docs.doxygen COMMAND Doxygen::doxygen ${CMAKE_CURRENT_BINARY_DIR}/Doxyfile
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(api_docs.doxygen PROPERTIES LABELS docs)
endif()
