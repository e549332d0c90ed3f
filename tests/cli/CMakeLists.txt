# `goniocal ports` / `goniocal rig info` as a user runs them, against the loop-back peer.
foreach(case ports info info_via_symlink_lossy usage unknown_port port_in_use garbage silent incompatible)
  goniocal_add_script_test(rig_${case} cli
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rig_cli_test.sh $<TARGET_FILE:goniocal> $<TARGET_FILE:goniocal_loopback_peer> ${case}
    TIMEOUT 60)
endforeach()
