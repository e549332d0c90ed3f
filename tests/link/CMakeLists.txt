# The host link over real pty pairs and sockets, against the loop-back peer process.
goniocal_add_gtest(link_test link
  SOURCES rig_link_test.cpp transport_test.cpp
  LIBS goniocal_link goniocal_transport
  TIMEOUT 60)
target_compile_definitions(link_test PRIVATE GONIOCAL_LOOPBACK_PEER="$<TARGET_FILE:goniocal_loopback_peer>")
add_dependencies(link_test goniocal_loopback_peer)
