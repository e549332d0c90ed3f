# Resuming runs after a crash of the host.
goniocal_add_gtest(resume_run_test resume SOURCES resume_run_test.cpp
  LIBS goniocal_acquisition goniocal_calib goniocal_run_check goniocal_test_support nlohmann_json::nlohmann_json TIMEOUT 900 OWN_NETWORK)
target_compile_definitions(resume_run_test PRIVATE GONIOCAL_CLI="$<TARGET_FILE:goniocal>"
  GONIOCAL_RIG_EMULATOR="$<TARGET_FILE:goniocal-rig-emulator>")
target_include_directories(resume_run_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/e2e)
add_dependencies(resume_run_test goniocal goniocal-rig-emulator)

# Power loss (docs/RELIABILITY.md "Power loss"): a traced run, then the states a power cut at
# every sync and between them would leave, checked and some resumed. The bounded form; the full
# one is tools/soak --power-loss.
add_executable(goniocal-power-loss power_loss_main.cpp)
target_link_libraries(goniocal-power-loss PRIVATE goniocal_power_loss goniocal_run_check goniocal_acquisition
  goniocal_calib goniocal_test_support)
goniocal_warnings(goniocal-power-loss)
add_dependencies(goniocal-power-loss goniocal goniocal-rig-emulator goniocal_power_loss_trace)
goniocal_add_script_test(power_loss resume OWN_NETWORK TIMEOUT 300
  COMMAND goniocal-power-loss --cli $<TARGET_FILE:goniocal> --rig $<TARGET_FILE:goniocal-rig-emulator>
          --shim $<TARGET_FILE:goniocal_power_loss_trace> --psi -2 2 2 --phi -2 2 2 --between 1 --random-cuts 1
          --resumes 0 --kinds torn,solving --nested 1 --seed 1)
# The replay's model and the io layer's syncs through it, on small programs with known outcomes.
add_executable(power_loss_probe power_loss_probe.cpp)
target_link_libraries(power_loss_probe PRIVATE goniocal_acquisition goniocal_io goniocal_stm32rom)
goniocal_warnings(power_loss_probe)
goniocal_add_gtest(power_loss_model_test resume SOURCES power_loss_model_test.cpp
  LIBS goniocal_power_loss goniocal_acquisition goniocal_test_support TIMEOUT 120)
target_compile_definitions(power_loss_model_test PRIVATE GONIOCAL_POWER_LOSS_PROBE="$<TARGET_FILE:power_loss_probe>"
  GONIOCAL_POWER_LOSS_SHIM="$<TARGET_FILE:goniocal_power_loss_trace>")
add_dependencies(power_loss_model_test power_loss_probe goniocal_power_loss_trace)
