# `cpack -G DEB` in a build tree makes libkf-dev, the way Debian users take a library: the
# headers in /usr/include/kf, the CMake package and the pkg-config file under /usr/share (kf is
# header-only, so the package is architecture-independent), and the README, the guides and the
# licence in /usr/share/doc/libkf-dev. It depends on Eigen's Debian package, which kf's CMake
# package and kf.pc find; the test consumer.deb builds it, unpacks it with dpkg-deb -x into a
# scratch root and builds a program against what it holds.
set(kf_doc_dir ${CMAKE_INSTALL_DATADIR}/doc/libkf-dev)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${kf_doc_dir})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${kf_doc_dir}/docs
        FILES_MATCHING PATTERN "*.md" PATTERN "img" EXCLUDE)
# Debian's place for a package's licence.
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${kf_doc_dir} RENAME copyright)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME libkf-dev)
set(CPACK_PACKAGE_VENDOR "the kf developers")
set(CPACK_PACKAGE_CONTACT "the kf developers")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION} (header-only library)")
set(CPACK_PACKAGE_DESCRIPTION "kf runs one state, process and measurement model as an EKF, a \
UKF or a square-root filter, with automatic Jacobians, no virtual calls and no heap in the filter \
loop.")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
# /usr, not the build's CMAKE_INSTALL_PREFIX (/usr/local): a package installs where dpkg puts
# packages. The CMake package and kf.pc find their prefix from where they lie, so they also
# work from an unpacked copy.
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # libkf-dev_0.1.0_all.deb
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE all)
set(CPACK_DEBIAN_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libeigen3-dev (>= 3.4)")
# A C++20 compiler and pkg-config are what a consumer needs beyond Eigen; neither is required.
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "g++ (>= 4:12) | clang (>= 1:14), cmake (>= 3.23), pkg-config")
set(CPACK_SOURCE_IGNORE_FILES "/build/;/\\\\.git/")
include(CPack)
