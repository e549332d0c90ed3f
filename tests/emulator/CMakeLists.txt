# Hardware-in-the-loop tests: the host (RigClient, the goniocal CLI) against goniocal-emulator
# over real ptys; faults injected through the emulator's control socket.
goniocal_add_gtest(emulator_hil_tests emulator
  SOURCES hil_test.cpp window_test.cpp
  LIBS goniocal_rig goniocal_test_support nlohmann_json::nlohmann_json
  TIMEOUT 120)
target_compile_definitions(emulator_hil_tests PRIVATE GONIOCAL_EMULATOR="$<TARGET_FILE:goniocal-emulator>")
add_dependencies(emulator_hil_tests goniocal-emulator)

if(TARGET goniocal)
  goniocal_add_script_test(cli_hil emulator
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli_hil.py $<TARGET_FILE:goniocal>
    TIMEOUT 180)
endif()

# The one emulator front (firmware/port/sim/emulator_cli.h): both emulators' options, and the rig
# emulator's firmware options at work (its camera takes the fake-camera port lock).
foreach(case options rig_on_tcp)
  goniocal_add_script_test(front_${case} emulator
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fronts_test.sh $<TARGET_FILE:goniocal> $<TARGET_FILE:goniocal-emulator>
            $<TARGET_FILE:goniocal-rig-emulator> ${case}
    TIMEOUT 120)
endforeach()
set_tests_properties(emulator.front_rig_on_tcp PROPERTIES RESOURCE_LOCK aravis_gige_loopback)
