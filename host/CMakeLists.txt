# One static library per module; each module's CMakeLists declares its own public/private links.
# Modules: io (errors, atomic files, journals), transport, link, rig, imageio (PNG, TIFF, PGM
# files), camera, vision (spot),
# chessboard, model (the camera model), calib (solvers), report (plots), flash (AN3155),
# acquisition; cli holds the thin `goniocal` front end.
set(GONIOCAL_HOST_MODULES io transport link rig flash imageio camera vision chessboard model calib report acquisition emulation web)
foreach(module IN LISTS GONIOCAL_HOST_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
add_subdirectory(cli)
