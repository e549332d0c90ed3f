# The emulator: the firmware core on Linux against a simulated plant.
#   goniocal_fw_sim      plant + board (virtual clock, port table, trigger hook): C11, used by
#                        the firmware unit tests and by the emulator
#   goniocal-emulator    the whole firmware on a pty/TCP with fault injection
add_library(goniocal_fw_sim STATIC plant.c board.c)
target_include_directories(goniocal_fw_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(goniocal_fw_sim PUBLIC goniocal_fw_core m)
goniocal_warnings(goniocal_fw_sim)

# The emulator as a library (embeddable: the unattended run attaches a virtual camera to its
# trigger hook) and as the goniocal-emulator program:
#   emulator.cpp          the paced loop and the serial byte path   emulator_control.cpp  the control language
#   endpoints.cpp         pty, TCP, control socket                  link_faults.cpp       damage on the line
#   emulator_cli.cpp      the command line of every emulator front  plant_config.cpp      the plant file
#   flashed_chip.cpp      the flash and the ROM bootloader behind ENTER_BOOTLOADER
# The emulated serial line (endpoints + link faults) is a library of its own: the tests' loop-back
# peer (tests/support) serves its line through it too.
add_library(goniocal_sim_line STATIC endpoints.cpp link_faults.cpp)
target_include_directories(goniocal_sim_line PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
goniocal_warnings(goniocal_sim_line)
add_library(goniocal_emulator STATIC emulator.cpp emulator_control.cpp emulator_cli.cpp plant_config.cpp flashed_chip.cpp)
target_include_directories(goniocal_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  PRIVATE ${PROJECT_SOURCE_DIR}/firmware/port/stm32f4)  # build_info.h: the image's version record
target_link_libraries(goniocal_emulator PUBLIC goniocal_fw_sim goniocal_sim_line PRIVATE goniocal_stm32rom goniocal_protocol
  nlohmann_json::nlohmann_json)
goniocal_warnings(goniocal_emulator)

add_executable(goniocal-emulator emulator_main.cpp)
target_link_libraries(goniocal-emulator PRIVATE goniocal_emulator)
goniocal_warnings(goniocal-emulator)
