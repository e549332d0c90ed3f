# Helpers shared by the test areas: child processes (emulator, fake camera, QEMU, CLI), temp dirs.
add_library(goniocal_test_support STATIC child_process.cpp)
target_include_directories(goniocal_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
goniocal_warnings(goniocal_test_support)

# Power loss (docs/RELIABILITY.md "Power loss"): the LD_PRELOAD shim that records a program's
# file operations under one directory, and the replay that builds what a power cut would leave.
add_library(goniocal_power_loss_trace MODULE power_loss_trace.c)
goniocal_warnings(goniocal_power_loss_trace)
target_compile_options(goniocal_power_loss_trace PRIVATE -U_FORTIFY_SOURCE)
target_link_libraries(goniocal_power_loss_trace PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
# The shim must not itself be instrumented: it runs inside every libc call it wraps.
target_compile_options(goniocal_power_loss_trace PRIVATE -fno-sanitize=all)
target_link_options(goniocal_power_loss_trace PRIVATE -fno-sanitize=all)
add_library(goniocal_power_loss STATIC power_loss.cpp)
target_include_directories(goniocal_power_loss PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
goniocal_warnings(goniocal_power_loss)
# goniocal_loopback_peer: a stand-in rig for the link and CLI tests (protocol endpoint, trivial
# table), on the emulator's pty, TCP listener and link-fault injector.
add_executable(goniocal_loopback_peer loopback_peer.cpp)
target_link_libraries(goniocal_loopback_peer PRIVATE goniocal_protocol goniocal_sim_line)
goniocal_warnings(goniocal_loopback_peer)
