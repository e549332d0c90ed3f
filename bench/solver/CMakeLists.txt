# bench_solver: accuracy against truth, reported sigma and the Cramer-Rao bound; the distance
# drift of the published model against the full model; solve speed. Run: bench_solver [section]
add_executable(bench_solver bench_solver.cpp)
target_link_libraries(bench_solver PRIVATE goniocal_calib)
goniocal_warnings(bench_solver)
