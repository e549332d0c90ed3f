# The rig controller firmware.
#   core/        portable C11 core: no heap, no hardware access; sees only include/port/*.h
#   port/sim/    the emulator: the same core on Linux against a simulated plant (host configure)
#   stm32rom/    a model of the STM32F405 ROM bootloader (AN3155), for the emulator and flash tests
#   port/stm32f4 the real target (cross configure with cmake/arm-none-eabi.cmake); the host
#                configure reaches it as an external project (see port/stm32f4/from_host.cmake)
add_subdirectory(core)
if(CMAKE_CROSSCOMPILING)
  add_subdirectory(port/stm32f4)
else()
  add_subdirectory(port/sim)
  add_subdirectory(stm32rom)
  include(port/stm32f4/from_host.cmake)
endif()
