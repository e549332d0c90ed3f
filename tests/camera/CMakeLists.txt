goniocal_add_gtest(camera_unit_tests camera SOURCES pixel_format_test.cpp replay_pipeline_test.cpp exposure_test.cpp
  LIBS goniocal_camera goniocal_vision)

# The Aravis tests serve a fake GigE camera, which owns 127.0.0.1:3956: OWN_NETWORK gives each
# case a loopback of its own (or, without unshare, serialises them; see cmake/GoniocalTest.cmake).
# Any other test that serves a GigE camera is OWN_NETWORK too.
goniocal_add_gtest(camera_aravis_tests camera SOURCES aravis_fake_camera_test.cpp
  LIBS goniocal_camera goniocal_vision PkgConfig::ARAVIS TIMEOUT 400 OWN_NETWORK)

# The emulated rig's camera as Aravis's own tools (arv-tool-0.8, arv-camera-test-0.8) see it.
foreach(case feature_tree no_packet_socket genicam_file restored)
  goniocal_add_script_test(rig_camera_${case} camera
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rig_camera_tools_test.sh $<TARGET_FILE:goniocal> $<TARGET_FILE:goniocal-rig-emulator>
            ${case}
    TIMEOUT 120 OWN_NETWORK)
endforeach()
