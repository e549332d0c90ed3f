# One static library per module, added in dependency order; each module's CMakeLists declares its
# own public/private links. Modules: io (errors, atomic files, durable directories, SHA-256, provenance),
# transport (pty, serial port, TCP), link (the protocol client), rig (RigClient, the rig API),
# flash (AN3155), imageio (PNG, TIFF, PGM, JPEG files), camera, vision (spot), chessboard, model
# (the camera model), calib (solvers, the calibration writer), report (plots), acquisition (the
# run), emulation (the emulated rig with its virtual camera), web (the HTTP server of the pages);
# cli holds the thin `goniocal` front end.
set(GONIOCAL_HOST_MODULES io transport link rig flash imageio camera vision chessboard model calib report acquisition emulation web)
foreach(module IN LISTS GONIOCAL_HOST_MODULES)
  add_subdirectory(${module})  # in dependency order; a missing module is a configure error
endforeach()
add_subdirectory(cli)
