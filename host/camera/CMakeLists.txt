# Camera backends (Aravis, V4L2, replay) behind one interface, the frame pipeline that turns a
# camera's frames into spot measurements, and exposure control.
add_library(goniocal_camera STATIC camera.cpp pixel_format.cpp aravis_camera.cpp v4l2_camera.cpp replay_camera.cpp grab.cpp
  spot_pipeline.cpp exposure_control.cpp)
target_include_directories(goniocal_camera PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_camera PUBLIC goniocal_io goniocal_vision opencv_core Threads::Threads
  PRIVATE PkgConfig::ARAVIS)
goniocal_warnings(goniocal_camera)
