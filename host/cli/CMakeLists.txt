# The `goniocal` executable. Each area adds its <area>_commands.cpp here and links its module.
add_executable(goniocal main.cpp style.cpp version_command.cpp completion_command.cpp)
target_compile_definitions(goniocal PRIVATE GONIOCAL_VERSION="${PROJECT_VERSION}")
target_link_libraries(goniocal PRIVATE goniocal_io CLI11::CLI11)
goniocal_warnings(goniocal)
target_sources(goniocal PRIVATE chessboard_commands.cpp)
target_link_libraries(goniocal PRIVATE goniocal_chessboard goniocal_calib_writer)
target_sources(goniocal PRIVATE solve_commands.cpp)
target_link_libraries(goniocal PRIVATE goniocal_calib goniocal_calib_writer goniocal_report goniocal_acquisition)
target_sources(goniocal PRIVATE rig_commands.cpp)
target_link_libraries(goniocal PRIVATE goniocal_rig nlohmann_json::nlohmann_json)
target_sources(goniocal PRIVATE camera_commands.cpp)
target_link_libraries(goniocal PRIVATE goniocal_camera goniocal_vision goniocal_imageio nlohmann_json::nlohmann_json)
target_sources(goniocal PRIVATE flash_commands.cpp)
# Where the installed firmware image is (packaging/CMakeLists.txt): beside the installed program
# (wherever the prefix was moved), then where this build's prefix puts it.
file(RELATIVE_PATH _firmware_from_bindir ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/goniocal/firmware)
set_source_files_properties(flash_commands.cpp PROPERTIES COMPILE_DEFINITIONS
  "GONIOCAL_FIRMWARE_DIR_FROM_BINDIR=\"${_firmware_from_bindir}\";GONIOCAL_FIRMWARE_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/goniocal/firmware\"")
target_link_libraries(goniocal PRIVATE goniocal_flash)
target_sources(goniocal PRIVATE rig_control_commands.cpp)
target_link_libraries(goniocal PRIVATE goniocal_rig goniocal_emulator nlohmann_json::nlohmann_json)
target_sources(goniocal PRIVATE run_commands.cpp)
target_link_libraries(goniocal PRIVATE goniocal_acquisition goniocal_calib)
