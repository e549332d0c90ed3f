goniocal_add_gtest(camera_unit_tests camera SOURCES pixel_format_test.cpp replay_pipeline_test.cpp exposure_test.cpp
  LIBS goniocal_camera goniocal_vision)

# The Aravis tests run as one CTest entry so that it can hold the loopback lock: only one fake
# GigE camera at a time may own 127.0.0.1:3956 (see fake_gige_camera.h). Any other test that
# serves a fake GigE camera on loopback should take RESOURCE_LOCK aravis_gige_loopback too.
add_executable(camera_aravis_tests aravis_fake_camera_test.cpp)
goniocal_warnings(camera_aravis_tests)
target_link_libraries(camera_aravis_tests PRIVATE goniocal_camera goniocal_vision PkgConfig::ARAVIS GTest::gtest GTest::gtest_main)
goniocal_add_script_test(aravis_fake_camera camera COMMAND camera_aravis_tests TIMEOUT 400)
set_tests_properties(camera.aravis_fake_camera PROPERTIES RESOURCE_LOCK aravis_gige_loopback)
