# qemu.*: the STM32F4 firmware image (built by firmware/port/stm32f4/from_host.cmake) boots in
# qemu-system-arm -M netduinoplus2 and the host talks to it over the emulated USART1 with the real
# protocol. Skipped when the cross compiler or QEMU is missing.
get_property(stm32_elf GLOBAL PROPERTY GONIOCAL_STM32F4_ELF)
get_property(stm32_bin GLOBAL PROPERTY GONIOCAL_STM32F4_BIN)
find_program(GONIOCAL_QEMU_SYSTEM_ARM qemu-system-arm)
find_package(Python3 COMPONENTS Interpreter)
if(NOT stm32_elf OR NOT GONIOCAL_QEMU_SYSTEM_ARM OR NOT Python3_Interpreter_FOUND)
  message(STATUS "qemu tests skipped (needs arm-none-eabi-gcc, qemu-system-arm and python3)")
  return()
endif()

# A C client on goniocal_protocol that checks IDENTIFY/GET_STATUS against the image's record.
add_executable(qemu_rig_probe rig_probe.c)
goniocal_warnings(qemu_rig_probe)
target_include_directories(qemu_rig_probe PRIVATE ${PROJECT_SOURCE_DIR}/firmware/port/stm32f4)
target_link_libraries(qemu_rig_probe PRIVATE goniocal_protocol)
# Building the probe also brings the image up to date, so `ctest` after a build sees both.
add_dependencies(qemu_rig_probe goniocal_fw_stm32f4_image)

set(run_qemu ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_qemu.py
    --qemu ${GONIOCAL_QEMU_SYSTEM_ARM} --elf ${stm32_elf} --timeout 60 --)

goniocal_add_script_test(identify_status qemu
  COMMAND ${run_qemu} $<TARGET_FILE:qemu_rig_probe> --port {port} --image ${stm32_bin}
  TIMEOUT 90)
goniocal_add_script_test(resync_after_garbage qemu
  COMMAND ${run_qemu} $<TARGET_FILE:qemu_rig_probe> --port {port} --image ${stm32_bin}
          --garbage 3000
  TIMEOUT 90)
goniocal_add_script_test(move_refused_before_homing qemu
  COMMAND ${run_qemu} $<TARGET_FILE:qemu_rig_probe> --port {port} --image ${stm32_bin} --try-move
  TIMEOUT 90)
goniocal_add_script_test(new_session_after_reconnect qemu
  COMMAND ${run_qemu} $<TARGET_FILE:qemu_rig_probe> --port {port} --image ${stm32_bin} --reconnect
  TIMEOUT 90)
goniocal_add_script_test(random_commands_answered qemu
  COMMAND ${run_qemu} $<TARGET_FILE:qemu_rig_probe> --port {port} --image ${stm32_bin}
          --random-commands 150 --timeout-ms 50000
  TIMEOUT 90)

# The same image with one flash byte inverted must never start (boot-time CRC check): it waits in
# the ROM bootloader (absent in QEMU, where the jump faults and resets) and never answers.
goniocal_add_script_test(corrupted_image_does_not_run qemu
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_qemu.py
          --qemu ${GONIOCAL_QEMU_SYSTEM_ARM} --elf ${stm32_elf} --timeout 60 --corrupt-last-byte --
          $<TARGET_FILE:qemu_rig_probe> --port {port} --image ${stm32_bin} --expect-no-link-ms 4000
  TIMEOUT 90)

# The real host CLI against the image: `goniocal rig info --port tcp://127.0.0.1:PORT --json`.
# The generous reply timeout covers the guest's boot on a loaded machine (bytes the host sends
# before the firmware enabled USART1 are dropped, as on the chip, and LINK_RESET is resent).
if(TARGET goniocal)
  goniocal_add_script_test(rig_info_cli qemu
    COMMAND ${run_qemu} ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_rig_info.py
            --image ${stm32_bin} -- $<TARGET_FILE:goniocal> rig info --port tcp://127.0.0.1:{port} --json
            --timeout-ms 15000
    TIMEOUT 90)
endif()
