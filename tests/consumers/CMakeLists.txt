# The ways a user consumes kf, each proven by building and running a separate program:
# find_package against a fresh `cmake --install` prefix, add_subdirectory, pkg-config alone, and
# the Debian package libkf-dev (cpack -G DEB, unpacked with dpkg-deb -x).
set(prefix ${CMAKE_CURRENT_BINARY_DIR}/prefix)
set(common -DKF_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DKF_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DPREFIX=${prefix} -DWORK=${CMAKE_CURRENT_BINARY_DIR} -DCXX=${CMAKE_CXX_COMPILER}
    -DCONSUMERS=${CMAKE_CURRENT_SOURCE_DIR} -DCMAKE_GENERATOR=${CMAKE_GENERATOR}
    -DCPACK=${CMAKE_CPACK_COMMAND})

add_test(NAME consumer.install COMMAND ${CMAKE_COMMAND} ${common} -DMODE=install -P
                                       ${CMAKE_CURRENT_SOURCE_DIR}/consume.cmake)
set_tests_properties(consumer.install PROPERTIES FIXTURES_SETUP kf_installed LABELS consumer)

foreach(mode find_package subdirectory pkg_config deb)
  add_test(NAME consumer.${mode} COMMAND ${CMAKE_COMMAND} ${common} -DMODE=${mode} -P
                                         ${CMAKE_CURRENT_SOURCE_DIR}/consume.cmake)
  set_tests_properties(consumer.${mode} PROPERTIES LABELS consumer
                                                   PASS_REGULAR_EXPRESSION "consumer ok")
endforeach()
set_tests_properties(consumer.find_package consumer.pkg_config PROPERTIES
                     FIXTURES_REQUIRED kf_installed)
