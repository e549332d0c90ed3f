# `chessboard_bench`: goniocal's detector against OpenCV's and mrgingham on exact renders.
add_executable(chessboard_bench chessboard_bench.cpp)
target_link_libraries(chessboard_bench PRIVATE goniocal_chessboard goniocal_imageio)
goniocal_warnings(chessboard_bench)
# `calibration_bench`: the Ceres bundle adjustment against OpenCV's calibrateCamera, on rendered
# views through the published camera.
add_executable(calibration_bench calibration_bench.cpp)
target_link_libraries(calibration_bench PRIVATE goniocal_chessboard)
goniocal_warnings(calibration_bench)
# `detect_timing`: the detector's time per frame on image files (profiling, the speed target).
add_executable(detect_timing detect_timing.cpp)
target_link_libraries(detect_timing PRIVATE goniocal_chessboard)
goniocal_warnings(detect_timing)
