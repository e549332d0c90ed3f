# Included by firmware/CMakeLists.txt in the host configure. When arm-none-eabi-gcc is installed,
# the firmware image is built as an external project of this same source tree with the cross
# toolchain, so `cmake --build` of a host preset builds the image too, and the tests check it:
#   firmware.image_size   the flash/RAM budget, measured on the real .elf with arm-none-eabi-size
#   qemu.*                tests/qemu/ boots the same .elf in QEMU (see tests/qemu/CMakeLists.txt)
# The image's paths are published as global properties GONIOCAL_STM32F4_ELF / _BIN / _TARGET.
find_program(GONIOCAL_ARM_GCC arm-none-eabi-gcc)
find_program(GONIOCAL_ARM_SIZE arm-none-eabi-size)
if(NOT GONIOCAL_ARM_GCC OR NOT GONIOCAL_ARM_SIZE)
  message(STATUS "arm-none-eabi-gcc not found: the STM32F4 image and its tests are skipped")
  return()
endif()

include(ExternalProject)
set(_stm32_binary_dir ${CMAKE_BINARY_DIR}/firmware-stm32f4)
set(_stm32_image_dir ${_stm32_binary_dir}/firmware/port/stm32f4)
set(_stm32_elf ${_stm32_image_dir}/goniocal-fw-stm32f4.elf)
set(_stm32_bin ${_stm32_image_dir}/goniocal-fw-stm32f4.bin)

ExternalProject_Add(goniocal_fw_stm32f4_image
  SOURCE_DIR ${PROJECT_SOURCE_DIR}
  BINARY_DIR ${_stm32_binary_dir}
  CMAKE_ARGS
    -DCMAKE_TOOLCHAIN_FILE=${PROJECT_SOURCE_DIR}/cmake/arm-none-eabi.cmake
    -DCMAKE_BUILD_TYPE=MinSizeRel
    -DGONIOCAL_WERROR=${GONIOCAL_WERROR}
  BUILD_COMMAND ${CMAKE_COMMAND} --build ${_stm32_binary_dir} --target goniocal_fw_stm32f4
  BUILD_ALWAYS ON # the inner build decides what is out of date
  INSTALL_COMMAND ""
  BUILD_BYPRODUCTS ${_stm32_elf} ${_stm32_bin} ${_stm32_image_dir}/goniocal-fw-stm32f4.hex
                   ${_stm32_image_dir}/goniocal-fw-stm32f4.json
  USES_TERMINAL_BUILD ON) # shows the size report; also keeps the nested build out of -j2's way

set_property(GLOBAL PROPERTY GONIOCAL_STM32F4_ELF ${_stm32_elf})
set_property(GLOBAL PROPERTY GONIOCAL_STM32F4_BIN ${_stm32_bin})
set_property(GLOBAL PROPERTY GONIOCAL_STM32F4_TARGET goniocal_fw_stm32f4_image)

goniocal_add_script_test(image_size firmware
  COMMAND ${CMAKE_COMMAND} -DELF=${_stm32_elf} -DSIZE_TOOL=${GONIOCAL_ARM_SIZE}
          -P ${CMAKE_CURRENT_LIST_DIR}/check_image_size.cmake
  TIMEOUT 30)
