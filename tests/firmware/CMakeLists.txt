# Unit tests of the firmware core on the host, against the simulated plant (firmware/port/sim);
# wire_test.cpp speaks to the whole firmware (dispatcher and link endpoint) through real frames.
goniocal_add_gtest(firmware_core_tests firmware
  SOURCES motion_test.cpp trigger_test.cpp fault_test.cpp config_test.cpp wire_test.cpp
  LIBS goniocal_fw_sim)
target_include_directories(firmware_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/firmware/core)
