# Flashing: image loaders, the ROM bootloader model, and (with the flasher) the whole path.
set(tiny_dir ${CMAKE_CURRENT_BINARY_DIR}/tiny)
if(ARM_NONE_EABI_GCC)
  get_filename_component(arm_bin ${ARM_NONE_EABI_GCC} DIRECTORY)
  add_custom_command(
    OUTPUT ${tiny_dir}/tiny.elf ${tiny_dir}/tiny.bin ${tiny_dir}/tiny.hex
    COMMAND ${CMAKE_COMMAND} -E make_directory ${tiny_dir}
    COMMAND ${ARM_NONE_EABI_GCC} -mcpu=cortex-m4 -mthumb -Os -nostdlib -ffreestanding
            -T ${CMAKE_CURRENT_SOURCE_DIR}/tiny_firmware.ld ${CMAKE_CURRENT_SOURCE_DIR}/tiny_firmware.c
            -o ${tiny_dir}/tiny.elf
    COMMAND ${arm_bin}/arm-none-eabi-objcopy -O binary ${tiny_dir}/tiny.elf ${tiny_dir}/tiny.bin
    COMMAND ${arm_bin}/arm-none-eabi-objcopy -O ihex ${tiny_dir}/tiny.elf ${tiny_dir}/tiny.hex
    DEPENDS tiny_firmware.c tiny_firmware.ld
    COMMENT "Cross-compiling the tiny test firmware")
  add_custom_target(flash_tiny_firmware ALL DEPENDS ${tiny_dir}/tiny.elf)
endif()

goniocal_add_gtest(flash_image_test flash SOURCES firmware_image_test.cpp entry_sequence_test.cpp LIBS goniocal_flash goniocal_protocol)
target_compile_definitions(flash_image_test PRIVATE TINY_FIRMWARE_DIR="${tiny_dir}")
if(TARGET flash_tiny_firmware)
  add_dependencies(flash_image_test flash_tiny_firmware)  # it reads the three images
endif()
goniocal_add_gtest(flash_rom_model_test flash SOURCES rom_model_test.cpp LIBS goniocal_stm32rom)

if(NOT STM32FLASH)
  set(STM32FLASH "")
endif()
goniocal_add_gtest(flash_cli_test flash SOURCES flash_cli_test.cpp
  LIBS goniocal_flash goniocal_protocol goniocal_test_support nlohmann_json::nlohmann_json TIMEOUT 300)
target_compile_definitions(flash_cli_test PRIVATE TINY_FIRMWARE_DIR="${tiny_dir}"
  GONIOCAL_CLI="$<TARGET_FILE:goniocal>" GONIOCAL_STM32ROM="$<TARGET_FILE:goniocal-stm32rom>"
  STM32FLASH="${STM32FLASH}" GONIOCAL_SERIALPORT_SHIM="$<TARGET_FILE:goniocal_serialport_shim>")
add_dependencies(flash_cli_test goniocal goniocal-stm32rom goniocal_serialport_shim)

# The real rig firmware, cross-compiled by the host build, flashed as .elf, .bin and .hex.
get_property(stm32_elf GLOBAL PROPERTY GONIOCAL_STM32F4_ELF)
get_property(stm32_target GLOBAL PROPERTY GONIOCAL_STM32F4_TARGET)
if(stm32_elf)
  target_compile_definitions(flash_cli_test PRIVATE GONIOCAL_FIRMWARE_ELF="${stm32_elf}")
  add_dependencies(flash_cli_test ${stm32_target})
  goniocal_add_gtest(flash_emulator_test flash SOURCES flash_emulator_test.cpp
    LIBS goniocal_flash goniocal_test_support nlohmann_json::nlohmann_json TIMEOUT 300)
  target_compile_definitions(flash_emulator_test PRIVATE GONIOCAL_FIRMWARE_ELF="${stm32_elf}"
    GONIOCAL_CLI="$<TARGET_FILE:goniocal>" GONIOCAL_EMULATOR="$<TARGET_FILE:goniocal-emulator>"
    STM32FLASH="${STM32FLASH}")
  add_dependencies(flash_emulator_test ${stm32_target} goniocal goniocal-emulator)
endif()
