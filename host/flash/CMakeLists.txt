add_library(goniocal_flash STATIC firmware_image.cpp an3155.cpp flasher.cpp)
target_link_libraries(goniocal_flash PUBLIC goniocal_io PRIVATE goniocal_protocol)
goniocal_warnings(goniocal_flash)
