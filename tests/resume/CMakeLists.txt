# Resuming runs after a crash of the host.
goniocal_add_gtest(resume_run_test resume SOURCES resume_run_test.cpp
  LIBS goniocal_acquisition goniocal_calib goniocal_run_check goniocal_test_support TIMEOUT 900 OWN_NETWORK)
target_compile_definitions(resume_run_test PRIVATE GONIOCAL_CLI="$<TARGET_FILE:goniocal>"
  GONIOCAL_RIG_EMULATOR="$<TARGET_FILE:goniocal-rig-emulator>")
target_include_directories(resume_run_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/e2e)
add_dependencies(resume_run_test goniocal goniocal-rig-emulator)
