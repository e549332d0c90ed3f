goniocal_add_gtest(spot_tests spot SOURCES spot_accuracy_test.cpp spot_flags_test.cpp spot_render_test.cpp
  LIBS goniocal_vision)
