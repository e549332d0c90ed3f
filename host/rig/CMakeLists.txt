# rig: the rig controller as host programs use it (RigClient over link::RigLink). Parameter names,
# units and ranges come from the protocol's table (goniocal/protocol/params.h).
add_library(goniocal_rig STATIC rig_client.cpp)
target_include_directories(goniocal_rig PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_rig PUBLIC goniocal_link goniocal_io)
goniocal_warnings(goniocal_rig)
