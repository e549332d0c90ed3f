# The camera model is header-only (templated on the scalar for Ceres Jets).
add_library(goniocal_model INTERFACE)
target_include_directories(goniocal_model INTERFACE ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_model INTERFACE Eigen3::Eigen)
