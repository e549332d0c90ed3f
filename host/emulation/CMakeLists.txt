# emulation: the emulated rig (firmware emulator + virtual GigE Vision camera + ground truth).
add_library(goniocal_emulation STATIC virtual_camera.cpp emulated_rig.cpp scene.cpp)
target_link_libraries(goniocal_emulation PUBLIC goniocal_emulator goniocal_calib goniocal_vision goniocal_chessboard goniocal_io
  PkgConfig::ARAVIS Threads::Threads PRIVATE nlohmann_json::nlohmann_json)
goniocal_warnings(goniocal_emulation)

add_executable(goniocal-rig-emulator rig_emulator_main.cpp)
target_link_libraries(goniocal-rig-emulator PRIVATE goniocal_emulation)
goniocal_warnings(goniocal-rig-emulator)
