# `goniocal ports` / `goniocal rig info` as a user runs them, against the loop-back peer.
# The shim lets libserialport open a pty (see serialport_shim.c) so the real-port path is tested.
add_library(goniocal_serialport_shim MODULE serialport_shim.c)
target_compile_options(goniocal_serialport_shim PRIVATE -Wall -Wextra -U_FORTIFY_SOURCE)
target_link_libraries(goniocal_serialport_shim PRIVATE ${CMAKE_DL_LIBS})
# The shim must not itself be instrumented: it runs inside every libc call it wraps.
target_compile_options(goniocal_serialport_shim PRIVATE -fno-sanitize=all)
target_link_options(goniocal_serialport_shim PRIVATE -fno-sanitize=all)

foreach(case ports info info_via_symlink_lossy info_tcp move_not_homed usage unknown_port port_in_use garbage silent incompatible
             serial_port_lossy serial_port_parity_on_pty run_devices_first)
  goniocal_add_script_test(rig_${case} cli
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rig_cli_test.sh $<TARGET_FILE:goniocal> $<TARGET_FILE:goniocal_loopback_peer>
            $<TARGET_FILE:goniocal_serialport_shim> ${case}
    TIMEOUT 60)
endforeach()

# Bad input to every program (docs/RELIABILITY.md, "Bad input"): exit codes and messages that
# name the place, and outputs written atomically.
foreach(case flags plan result_json plant_and_scene run_directory atomic_output)
  goniocal_add_script_test(bad_input_${case} cli
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_test.sh $<TARGET_FILE:goniocal> $<TARGET_FILE:goniocal-emulator>
            $<TARGET_FILE:goniocal-rig-emulator> ${case}
    TIMEOUT 60)
endforeach()

# The command line's shared conventions (host/cli/style.h): Usage, typos, one-line errors,
# -q/-v, examples and defaults in every --help.
foreach(case usage typo errors verbosity help inputs simulate_limit stdout quiet)
  goniocal_add_script_test(command_line_${case} cli
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/command_line_test.sh $<TARGET_FILE:goniocal> ${case}
    TIMEOUT 120)
endforeach()

# `goniocal --version [--json]`: version, git commit, build date, library versions.
goniocal_add_script_test(version cli
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/version_test.sh $<TARGET_FILE:goniocal> ${PROJECT_SOURCE_DIR}
  TIMEOUT 30)
