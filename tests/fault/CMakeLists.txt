# Fault injection against the emulated rig (OWN_NETWORK, as e2e and camera).
# run_check: a finished run against the ground truth (also goniocal-run-check, for tools/soak).
add_library(goniocal_run_check STATIC run_check.cpp)
target_include_directories(goniocal_run_check PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(goniocal_run_check PUBLIC goniocal_acquisition goniocal_calib PRIVATE nlohmann_json::nlohmann_json)
goniocal_warnings(goniocal_run_check)
add_executable(goniocal-run-check run_check_main.cpp)
target_link_libraries(goniocal-run-check PRIVATE goniocal_run_check)
goniocal_warnings(goniocal-run-check)

foreach(pair IN ITEMS "fault_run_test;run_faults_test.cpp" "fault_soak_test;soak_test.cpp")
  list(GET pair 0 name)
  list(GET pair 1 source)
  goniocal_add_gtest(${name} fault SOURCES ${source}
    LIBS goniocal_run_check goniocal_test_support nlohmann_json::nlohmann_json TIMEOUT 900 OWN_NETWORK)
  target_compile_definitions(${name} PRIVATE GONIOCAL_CLI="$<TARGET_FILE:goniocal>"
    GONIOCAL_RIG_EMULATOR="$<TARGET_FILE:goniocal-rig-emulator>")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/e2e ${PROJECT_SOURCE_DIR}/tests/emulator)
  target_compile_definitions(${name} PRIVATE GONIOCAL_EMULATOR="$<TARGET_FILE:goniocal-emulator>")
  add_dependencies(${name} goniocal goniocal-rig-emulator)
endforeach()

# Firmware safety through the protocol, against goniocal-emulator alone (no camera, no port lock).
goniocal_add_gtest(fault_firmware_safety_test fault SOURCES firmware_safety_test.cpp
  LIBS goniocal_rig goniocal_test_support nlohmann_json::nlohmann_json TIMEOUT 120)
target_compile_definitions(fault_firmware_safety_test PRIVATE GONIOCAL_EMULATOR="$<TARGET_FILE:goniocal-emulator>")
target_include_directories(fault_firmware_safety_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/emulator)
add_dependencies(fault_firmware_safety_test goniocal-emulator)
