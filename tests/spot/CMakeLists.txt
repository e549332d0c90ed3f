goniocal_add_gtest(spot_tests spot SOURCES spot_accuracy_test.cpp spot_flags_test.cpp spot_render_test.cpp
  LIBS goniocal_vision)
goniocal_add_gtest(spot_cli_tests spot SOURCES spot_cli_test.cpp
  LIBS goniocal_vision goniocal_imageio nlohmann_json::nlohmann_json)
target_compile_definitions(spot_cli_tests PRIVATE GONIOCAL_EXE="$<TARGET_FILE:goniocal>")
add_dependencies(spot_cli_tests goniocal)
# The image codec (host/imageio) against OpenCV's imgcodecs, which it replaced: the one test
# program that still loads imgcodecs (and GDAL behind it).
goniocal_add_gtest(spot_image_codec_test spot SOURCES image_codec_test.cpp
  LIBS goniocal_imageio opencv_imgcodecs opencv_imgproc TIFF::TIFF)
