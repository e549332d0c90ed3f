goniocal_add_gtest(solver_tests solver
  SOURCES conventions_test.cpp observations_test.cpp solve_test.cpp table_errors_test.cpp uncertainty_test.cpp
  LIBS goniocal_calib Ceres::ceres
  TIMEOUT 300)  # the Monte-Carlo test takes ~90 s under ASan on a busy machine (~1 s in RelWithDebInfo)
goniocal_add_script_test(cli solver
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:goniocal> ${PROJECT_SOURCE_DIR})
goniocal_add_gtest(solver_result_format_test solver
  SOURCES result_format_test.cpp
  LIBS goniocal_calib_writer goniocal_calib goniocal_io nlohmann_json::nlohmann_json)
