# host/rig: RigClient (degrees, seconds, typed faults) over the link, against the loop-back peer.
goniocal_add_gtest(rig_client_test rig
  SOURCES rig_client_test.cpp
  LIBS goniocal_rig goniocal_test_support
  TIMEOUT 60)
target_compile_definitions(rig_client_test PRIVATE GONIOCAL_LOOPBACK_PEER="$<TARGET_FILE:goniocal_loopback_peer>")
add_dependencies(rig_client_test goniocal_loopback_peer)
