# Installing goniocal (packaging/CMakeLists.txt): `cmake --install` into a scratch prefix and the
# installed programs run from there (about 1 s a case; the man_pages and completion cases run
# goniocal once per command). Building and installing the Debian packages into a Debian 12 root
# takes minutes: tools/package-test, not CTest.
foreach(case layout man_pages completion flash)
  goniocal_add_script_test(install_${case} packaging
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_VERSION} ${case}
    TIMEOUT 120)
endforeach()

# `goniocal ports`' rig marks and `--port auto`: the links the udev rule makes, on real ptys.
goniocal_add_gtest(packaging_rig_ports_test packaging SOURCES rig_ports_test.cpp
  LIBS goniocal_transport goniocal_test_support)
