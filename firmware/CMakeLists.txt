# The rig controller firmware.
#   core/        portable C11 core: no heap, no hardware access; sees only include/port/*.h
#   port/sim/    the emulator: the same core on Linux against a simulated plant (host configure)
#   stm32rom/    a model of the STM32F405 ROM bootloader (AN3155), for the emulator and flash tests
#   port/stm32f4 the real target (cross configure with cmake/arm-none-eabi.cmake); the host
#                configure reaches it as an external project (see port/stm32f4/from_host.cmake)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/core/CMakeLists.txt)
  add_subdirectory(core)
endif()
if(CMAKE_CROSSCOMPILING)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/port/stm32f4/CMakeLists.txt)
    add_subdirectory(port/stm32f4)
  endif()
else()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/port/sim/CMakeLists.txt)
    add_subdirectory(port/sim)
  endif()
  add_subdirectory(stm32rom)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/port/stm32f4/from_host.cmake)
    include(port/stm32f4/from_host.cmake)
  endif()
endif()
