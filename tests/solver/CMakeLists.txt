goniocal_add_gtest(solver_tests solver
  SOURCES solve_test.cpp
  LIBS goniocal_calib)
