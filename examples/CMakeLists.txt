# kf's examples: the quick start (the README's code), the hydrofoil AHRS/INS app and the GNSS/INS
# on real recordings (kf-gnss-ins).
add_executable(quick_start quick_start.cpp)
target_link_libraries(quick_start PRIVATE kf::kf kf_warnings)
if(KF_BUILD_TESTS)
  add_test(NAME example.quick_start COMMAND quick_start)
  set_tests_properties(example.quick_start PROPERTIES LABELS example)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hydrofoil/CMakeLists.txt)
  add_subdirectory(hydrofoil)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/gnss_ins/CMakeLists.txt)
  add_subdirectory(gnss_ins)
endif()
