# goniocal_fw_core: the portable firmware core (C11, no heap, no hardware access). Built in the
# host configure (unit tests, emulator) and in the arm cross configure (the image).
add_library(goniocal_fw_core STATIC
  config.c
  core.c
  dispatch.c
  events.c
  firmware.c
  homing.c
  motion.c
  profile.c
  safety.c
  trigger.c)
target_include_directories(goniocal_fw_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../include)
goniocal_warnings(goniocal_fw_core)
target_link_libraries(goniocal_fw_core PUBLIC goniocal_protocol)
