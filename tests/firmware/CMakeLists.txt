# Unit tests of the firmware core on the host, against the simulated plant (firmware/port/sim).
goniocal_add_gtest(firmware_core_tests firmware
  SOURCES motion_test.cpp trigger_test.cpp fault_test.cpp config_test.cpp
  LIBS goniocal_fw_sim)
