# link: the protocol client over a transport, and the loop-back peer used by tests and the demo.
add_library(goniocal_link STATIC rig_link.cpp rig_link_commands.cpp)
target_include_directories(goniocal_link PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_link PUBLIC goniocal_protocol goniocal_transport goniocal_io Threads::Threads)
goniocal_warnings(goniocal_link)

add_executable(goniocal_loopback_peer loopback_peer.cpp)
target_include_directories(goniocal_loopback_peer PRIVATE ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_loopback_peer PRIVATE goniocal_protocol)
goniocal_warnings(goniocal_loopback_peer)
