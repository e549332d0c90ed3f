# The `goniocal` executable. Each area adds its <area>_commands.cpp here and links its module.
add_executable(goniocal main.cpp version_command.cpp)
target_compile_definitions(goniocal PRIVATE GONIOCAL_VERSION="${PROJECT_VERSION}")
target_link_libraries(goniocal PRIVATE goniocal_io CLI11::CLI11)
goniocal_warnings(goniocal)
target_sources(goniocal PRIVATE chessboard_commands.cpp)
target_link_libraries(goniocal PRIVATE goniocal_chessboard)
target_sources(goniocal PRIVATE solve_commands.cpp)
target_link_libraries(goniocal PRIVATE goniocal_calib goniocal_report)
