# The STM32F405 firmware image (cross configure only: cmake --preset stm32f4).
# Produces goniocal-fw-stm32f4.elf/.bin/.hex (and the record as .json), stamps the version record and checks the budget.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

set(port_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(image goniocal-fw-stm32f4)

add_executable(goniocal_fw_stm32f4
  startup.c
  main.c
  board_port.c
  build_info.c
  bootloader.c
  clock.c
  encoder.c
  exposure.c
  gpio.c
  reset_cause.c
  safety_inputs.c
  step_timer.c
  timebase.c
  trigger_pulse.c
  unique_id.c
  usart.c
  watchdog.c)
target_link_libraries(goniocal_fw_stm32f4 PRIVATE goniocal_fw_core goniocal_protocol)
set_target_properties(goniocal_fw_stm32f4 PROPERTIES OUTPUT_NAME ${image} SUFFIX .elf
  LINK_DEPENDS ${port_dir}/stm32f405.ld)
goniocal_warnings(goniocal_fw_stm32f4)
target_compile_definitions(goniocal_fw_stm32f4 PRIVATE
  GONIOCAL_FIRMWARE_VERSION="${PROJECT_VERSION}")
target_link_options(goniocal_fw_stm32f4 PRIVATE
  -T${port_dir}/stm32f405.ld
  -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${image}.map)

# A new commit relinks the image, so the stamp below gives it the tree's build id.
set(build_id_file ${CMAKE_CURRENT_BINARY_DIR}/build_id.txt)
add_custom_target(goniocal_fw_stm32f4_build_id
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${build_id_file}
          -P ${port_dir}/build_id_changed.cmake
  BYPRODUCTS ${build_id_file}
  COMMENT "Checking the firmware's build id"
  VERBATIM)
add_dependencies(goniocal_fw_stm32f4 goniocal_fw_stm32f4_build_id)
set_property(TARGET goniocal_fw_stm32f4 APPEND PROPERTY LINK_DEPENDS ${build_id_file})

set(out ${CMAKE_CURRENT_BINARY_DIR}/${image})
add_custom_command(TARGET goniocal_fw_stm32f4 POST_BUILD
  COMMAND ${Python3_EXECUTABLE} ${port_dir}/tools/stamp_image.py
          --elf $<TARGET_FILE:goniocal_fw_stm32f4> --objcopy ${CMAKE_OBJCOPY}
          --source-dir ${PROJECT_SOURCE_DIR} --bin ${out}.bin --hex ${out}.hex
          --record-json ${out}.json
  COMMAND ${CMAKE_COMMAND} -DELF=$<TARGET_FILE:goniocal_fw_stm32f4> -DSIZE_TOOL=${CMAKE_SIZE}
          -P ${port_dir}/check_image_size.cmake
  BYPRODUCTS ${out}.bin ${out}.hex ${out}.json
  COMMENT "Stamping ${image} (version record, .bin, .hex, .json) and checking the size budget"
  VERBATIM)
