# Solvers, observations, results and exports. OpenCV appears only in export.cpp (FileStorage).
add_library(goniocal_calib STATIC
  result.cpp export.cpp observations.cpp rotary_solver.cpp uncertainty.cpp simulate.cpp validation.cpp)
target_include_directories(goniocal_calib PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_calib
  PUBLIC goniocal_model goniocal_io Eigen3::Eigen
  PRIVATE Ceres::ceres ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
goniocal_warnings(goniocal_calib)
