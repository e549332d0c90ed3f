# acquisition: the unattended run's plan, journal and run loop.
add_library(goniocal_acquisition STATIC plan.cpp journal.cpp)
target_link_libraries(goniocal_acquisition PUBLIC goniocal_io PRIVATE goniocal_protocol nlohmann_json::nlohmann_json)
goniocal_warnings(goniocal_acquisition)
