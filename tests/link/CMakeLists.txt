# The host link over real pty pairs and sockets, against the loop-back peer process.
goniocal_add_gtest(link_test link
  SOURCES rig_link_test.cpp transport_test.cpp
  LIBS goniocal_link goniocal_transport goniocal_test_support
  TIMEOUT 60)
target_compile_definitions(link_test PRIVATE GONIOCAL_LOOPBACK_PEER="$<TARGET_FILE:goniocal_loopback_peer>")
add_dependencies(link_test goniocal_loopback_peer)

# The same link through libserialport on a pty, under the LD_PRELOAD shim of tests/cli. One CTest
# (the preload must be in the environment before the process starts).
add_executable(link_serialport_shim_test serialport_shim_test.cpp)
goniocal_warnings(link_serialport_shim_test)
target_link_libraries(link_serialport_shim_test PRIVATE goniocal_link goniocal_test_support GTest::gtest GTest::gtest_main)
target_compile_definitions(link_serialport_shim_test PRIVATE
  GONIOCAL_LOOPBACK_PEER="$<TARGET_FILE:goniocal_loopback_peer>")
add_dependencies(link_serialport_shim_test goniocal_loopback_peer goniocal_serialport_shim)
goniocal_add_script_test(serialport_shim link
  COMMAND ${CMAKE_COMMAND} -E env LD_PRELOAD=$<TARGET_FILE:goniocal_serialport_shim>
          ASAN_OPTIONS=verify_asan_link_order=0 $<TARGET_FILE:link_serialport_shim_test>
  TIMEOUT 60)
