# Spot centroiding benchmarks (issue 5): accuracy against the Cramer-Rao bound and cv::moments,
# speed at 2048x2048, pipeline and Aravis fake-camera throughput. Figures in docs/BENCHMARKS.md.
add_executable(bench_spot_accuracy spot_accuracy_bench.cpp)
target_link_libraries(bench_spot_accuracy PRIVATE goniocal_vision opencv_imgproc)
goniocal_warnings(bench_spot_accuracy)

add_executable(bench_spot_speed spot_speed_bench.cpp)
target_link_libraries(bench_spot_speed PRIVATE goniocal_camera goniocal_vision opencv_imgproc PkgConfig::ARAVIS)
target_include_directories(bench_spot_speed PRIVATE ${PROJECT_SOURCE_DIR}/tests/camera)
goniocal_warnings(bench_spot_speed)
