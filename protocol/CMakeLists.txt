# The wire protocol: one C99 library, compiled unchanged by the host and by the firmware (the
# arm-none-eabi cross configure reaches this file too, so it must not use host packages).
add_library(goniocal_protocol STATIC
  src/crc32.c
  src/cobs.c
  src/frame.c
  src/messages.c
  src/params.c
  src/link.c)
target_include_directories(goniocal_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
set_target_properties(goniocal_protocol PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
goniocal_warnings(goniocal_protocol)
target_compile_options(goniocal_protocol PRIVATE -pedantic)

if(NOT CMAKE_CROSSCOMPILING)
  # Host-only: prints SPEC.md's message tables from the table above (checked by tests/protocol).
  add_executable(print_spec_tables tools/print_spec_tables.c)
  target_link_libraries(print_spec_tables PRIVATE goniocal_protocol)
  goniocal_warnings(print_spec_tables)
endif()
