# End to end: goniocal run against the emulated rig. Its camera serves GigE Vision on port 3956,
# which one camera per network can own: OWN_NETWORK (see cmake/GoniocalTest.cmake).
goniocal_add_gtest(e2e_run_test e2e SOURCES run_test.cpp
  LIBS goniocal_acquisition goniocal_calib goniocal_chessboard goniocal_test_support nlohmann_json::nlohmann_json TIMEOUT 900 OWN_NETWORK)
target_compile_definitions(e2e_run_test PRIVATE GONIOCAL_CLI="$<TARGET_FILE:goniocal>"
  GONIOCAL_RIG_EMULATOR="$<TARGET_FILE:goniocal-rig-emulator>")
target_include_directories(e2e_run_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(e2e_run_test goniocal goniocal-rig-emulator)
