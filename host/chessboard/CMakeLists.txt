# The improved chessboard: pattern, exact renderer, detector, ChArUco boards (OpenCV aruco) and
# Zhang calibration (OpenCV's start, Ceres bundle adjustment) (issue 7).
add_library(goniocal_chessboard STATIC
  pattern.cpp
  render.cpp
  bars.cpp
  corner_response.cpp
  refine.cpp
  detect.cpp
  plain_detect.cpp
  calibrate.cpp
  charuco.cpp
)
target_include_directories(goniocal_chessboard PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_include_directories(goniocal_chessboard SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(goniocal_chessboard PUBLIC goniocal_io goniocal_calib ${OpenCV_LIBS} PRIVATE goniocal_imageio Ceres::ceres nlohmann_json::nlohmann_json)
goniocal_warnings(goniocal_chessboard)
