# A model of the STM32F405 ROM bootloader (AN3155) for the emulator and the flashing tests.
add_library(goniocal_stm32rom STATIC stm32rom.c)
target_include_directories(goniocal_stm32rom PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
goniocal_warnings(goniocal_stm32rom)

add_executable(goniocal-stm32rom stm32rom_main.c)
target_link_libraries(goniocal-stm32rom PRIVATE goniocal_stm32rom)
goniocal_warnings(goniocal-stm32rom)
