# The camera models of host/model: one typed suite over goniocal's model and OpenCV's, the
# conversions between them, and the table-to-camera chain.
goniocal_add_gtest(model_tests model
  SOURCES camera_models_test.cpp table_chain_test.cpp
  LIBS goniocal_model Ceres::ceres ${OpenCV_LIBS})
target_include_directories(model_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
