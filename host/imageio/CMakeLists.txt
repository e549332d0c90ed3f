# imageio: PNG, TIFF and PGM files through libpng and libtiff (not OpenCV's imgcodecs, whose
# Debian build links GDAL's ~114 libraries into every program and costs ~0.2 s per start).
add_library(goniocal_imageio STATIC image_codec.cpp png_codec.cpp tiff_codec.cpp pgm_codec.cpp jpeg_codec.cpp)
target_include_directories(goniocal_imageio PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_imageio PUBLIC goniocal_io opencv_core PRIVATE PNG::PNG TIFF::TIFF JPEG::JPEG)
goniocal_warnings(goniocal_imageio)
