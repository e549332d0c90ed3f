# Plots and the summary of a calibration result (OpenCV drawing only).
add_library(goniocal_report STATIC report.cpp plot.cpp view_plots.cpp projection_uncertainty.cpp)
target_include_directories(goniocal_report PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_report PUBLIC goniocal_calib PRIVATE goniocal_io goniocal_imageio ${OpenCV_LIBS})
goniocal_warnings(goniocal_report)
