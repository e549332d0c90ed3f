# Solvers, observations, results and exports. OpenCV appears only in export.cpp (FileStorage).
add_library(goniocal_calib STATIC
  result.cpp export.cpp observations.cpp rotary_solver.cpp uncertainty.cpp simulate.cpp validation.cpp)
target_include_directories(goniocal_calib PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_calib
  PUBLIC goniocal_model goniocal_io Eigen3::Eigen
  PRIVATE Ceres::ceres ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
goniocal_warnings(goniocal_calib)

# The writer of everything a calibration leaves (RESULT.json, exports, report): a library above
# goniocal_report, which draws results, so it is not part of goniocal_calib.
add_library(goniocal_calib_writer STATIC writer.cpp)
target_link_libraries(goniocal_calib_writer PUBLIC goniocal_calib PRIVATE goniocal_report goniocal_io)
goniocal_warnings(goniocal_calib_writer)
