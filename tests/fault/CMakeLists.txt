# Fault injection against the emulated rig (shares the fake-camera port lock with e2e and camera).
goniocal_add_gtest(fault_run_test fault SOURCES run_faults_test.cpp
  LIBS goniocal_acquisition goniocal_calib goniocal_test_support TIMEOUT 900 RESOURCE_LOCK aravis_gige_loopback)
target_compile_definitions(fault_run_test PRIVATE GONIOCAL_CLI="$<TARGET_FILE:goniocal>"
  GONIOCAL_RIG_EMULATOR="$<TARGET_FILE:goniocal-rig-emulator>")
target_include_directories(fault_run_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/e2e)
add_dependencies(fault_run_test goniocal goniocal-rig-emulator)
