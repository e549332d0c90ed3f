# Toolchain for the rig controller image: STM32F405 (Cortex-M4F) with Debian's arm-none-eabi-gcc 12
# and newlib-nano. Used by the `stm32f4` preset and by firmware/port/stm32f4/from_host.cmake.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

find_program(GONIOCAL_ARM_GCC arm-none-eabi-gcc REQUIRED)
get_filename_component(_arm_bin_dir ${GONIOCAL_ARM_GCC} DIRECTORY)
set(CMAKE_C_COMPILER ${GONIOCAL_ARM_GCC})
set(CMAKE_CXX_COMPILER ${_arm_bin_dir}/arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER ${GONIOCAL_ARM_GCC})
set(CMAKE_OBJCOPY ${_arm_bin_dir}/arm-none-eabi-objcopy CACHE FILEPATH "objcopy for the image")
set(CMAKE_SIZE ${_arm_bin_dir}/arm-none-eabi-size CACHE FILEPATH "size tool for the budget check")

# No host-style executables can be linked before the startup code and linker script exist.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(GONIOCAL_MCU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
# -g costs no flash: debug sections stay in the .elf, never in the .bin.
set(CMAKE_C_FLAGS_INIT "${GONIOCAL_MCU_FLAGS} -g -ffunction-sections -fdata-sections -fno-common")
set(CMAKE_CXX_FLAGS_INIT "${GONIOCAL_MCU_FLAGS} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti")
set(CMAKE_ASM_FLAGS_INIT "${GONIOCAL_MCU_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT
    "${GONIOCAL_MCU_FLAGS} --specs=nano.specs --specs=nosys.specs -nostartfiles -Wl,--gc-sections")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
