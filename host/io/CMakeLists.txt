add_library(goniocal_io STATIC atomic_file.cpp format.cpp progress.cpp provenance.cpp sha256.cpp verbosity.cpp)
target_include_directories(goniocal_io PUBLIC ${PROJECT_SOURCE_DIR}/host)
goniocal_warnings(goniocal_io)

# io/build_info_values.h: the version, git commit, build date and library versions that
# io::build_info() reports, refreshed on every build (rewritten only when it changes).
set(build_info_header ${CMAKE_CURRENT_BINARY_DIR}/generated/io/build_info_values.h)
add_custom_target(goniocal_build_info
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DTEMPLATE=${CMAKE_CURRENT_SOURCE_DIR}/build_info_values.h.in
    -DOUTPUT=${build_info_header}
    -DGONIOCAL_VERSION=${PROJECT_VERSION}
    -DGONIOCAL_CERES_VERSION=${Ceres_VERSION}
    -DGONIOCAL_OPENCV_VERSION=${OpenCV_VERSION}
    -DGONIOCAL_ARAVIS_VERSION=${ARAVIS_VERSION}
    -DGONIOCAL_SERIALPORT_VERSION=${SERIALPORT_VERSION}
    -DGONIOCAL_EIGEN_VERSION=${Eigen3_VERSION}
    -P ${PROJECT_SOURCE_DIR}/cmake/BuildInfo.cmake
  BYPRODUCTS ${build_info_header}
  COMMENT "" VERBATIM)
add_dependencies(goniocal_io goniocal_build_info)
target_include_directories(goniocal_io PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
