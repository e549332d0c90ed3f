# acquisition: the unattended run's plan, journal and run loop.
add_library(goniocal_acquisition STATIC plan.cpp journal.cpp run.cpp)
target_link_libraries(goniocal_acquisition PUBLIC goniocal_io
  PRIVATE goniocal_protocol goniocal_link goniocal_camera goniocal_vision goniocal_calib goniocal_report goniocal_chessboard goniocal_imageio
  nlohmann_json::nlohmann_json ${OpenCV_LIBS})
goniocal_warnings(goniocal_acquisition)
