# The camera model is header-only (templated on the scalar for Ceres Jets).
add_library(goniocal_model INTERFACE)
target_include_directories(goniocal_model INTERFACE ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_model INTERFACE Eigen3::Eigen)
# Under AddressSanitizer Eigen switches to its own offset aligned_malloc, but the prebuilt Debian
# libceres frees Eigen buffers with plain free(): a bad-free whenever a heap matrix crosses the
# boundary (ceres::Covariance does). glibc's malloc is 16-byte aligned on x86-64, which is all
# Eigen needs without AVX, so keep Eigen's normal allocator in sanitizer builds too.
if(GONIOCAL_SANITIZE MATCHES "address")
  target_compile_definitions(goniocal_model INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
