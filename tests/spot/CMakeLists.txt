goniocal_add_gtest(spot_tests spot SOURCES spot_accuracy_test.cpp spot_flags_test.cpp spot_render_test.cpp
  LIBS goniocal_vision)
goniocal_add_gtest(spot_cli_tests spot SOURCES spot_cli_test.cpp
  LIBS goniocal_vision opencv_imgcodecs nlohmann_json::nlohmann_json)
target_compile_definitions(spot_cli_tests PRIVATE GONIOCAL_EXE="$<TARGET_FILE:goniocal>")
add_dependencies(spot_cli_tests goniocal)
