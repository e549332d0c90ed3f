goniocal_add_gtest(report_figures_test report
  SOURCES figures_test.cpp projection_uncertainty_test.cpp
  LIBS goniocal_report goniocal_calib ${OpenCV_LIBS})
