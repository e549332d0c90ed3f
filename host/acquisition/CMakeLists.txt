# acquisition: the unattended run's plan, journal and run loop.
add_library(goniocal_acquisition STATIC plan.cpp plan_describe.cpp journal.cpp run.cpp measure.cpp frame_matcher.cpp
  spot_search.cpp solve_run.cpp run_stats.cpp stop_request.cpp event_log.cpp)
target_link_libraries(goniocal_acquisition PUBLIC goniocal_io
  PRIVATE goniocal_protocol goniocal_rig goniocal_camera goniocal_vision goniocal_calib goniocal_calib_writer goniocal_report goniocal_chessboard goniocal_imageio
  nlohmann_json::nlohmann_json ${OpenCV_LIBS})
goniocal_warnings(goniocal_acquisition)
