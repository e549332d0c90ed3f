# Helpers shared by the test areas: child processes (emulator, fake camera, QEMU, CLI), temp dirs.
add_library(goniocal_test_support STATIC child_process.cpp)
target_include_directories(goniocal_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
goniocal_warnings(goniocal_test_support)
