# The spot centroider and the spot renderer (the emulator's virtual camera renders with it too).
add_library(goniocal_vision STATIC spot.cpp spot_background.cpp spot_detect.cpp spot_estimators.cpp spot_render.cpp spot_average.cpp image_file.cpp)
target_include_directories(goniocal_vision PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_vision PUBLIC goniocal_io opencv_core PRIVATE goniocal_imageio opencv_imgproc Eigen3::Eigen)
goniocal_warnings(goniocal_vision)
