# Static checks of the C that runs on the MCU, as CTest tests that read this build's
# compile_commands.json: AREA.static_clang_tidy and AREA.static_cppcheck for
#   firmware  firmware/core/ and firmware/include/ (the portable core and its headers)
#   protocol  protocol/ (the wire library both sides compile, and its spec-table tool)
# Both tools come from tools/setup; without them the tests fail and say so.
find_program(GONIOCAL_CLANG_TIDY NAMES clang-tidy clang-tidy-14)
find_program(GONIOCAL_CPPCHECK NAMES cppcheck)

function(goniocal_add_static_checks area)
  set(script ${PROJECT_SOURCE_DIR}/cmake/static_check.sh)
  goniocal_add_script_test(static_clang_tidy ${area}
    COMMAND sh ${script} clang-tidy "${GONIOCAL_CLANG_TIDY}" ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} ${ARGN}
    TIMEOUT 300 LABELS static)
  goniocal_add_script_test(static_cppcheck ${area}
    COMMAND sh ${script} cppcheck "${GONIOCAL_CPPCHECK}" ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR} ${ARGN}
    TIMEOUT 300 LABELS static)
endfunction()

goniocal_add_static_checks(firmware firmware/core firmware/include)
goniocal_add_static_checks(protocol protocol)
