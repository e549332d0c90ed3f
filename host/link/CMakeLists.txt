# link: the protocol client over a transport.
add_library(goniocal_link STATIC rig_link.cpp rig_link_commands.cpp)
target_include_directories(goniocal_link PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_link PUBLIC goniocal_protocol goniocal_transport goniocal_io Threads::Threads)
goniocal_warnings(goniocal_link)
