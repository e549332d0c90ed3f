# goniocal_add_gtest(NAME AREA SOURCES... [LIBS ...] [TIMEOUT s] [LABELS ...])
# Each test case becomes a CTest test named AREA.Suite.Case, so `ctest -R AREA` runs one area.
include(GoogleTest)
set(GONIOCAL_TEST_AREAS protocol firmware qemu emulator solver spot camera chessboard e2e resume flash fault fuzz link cli acquisition)

function(goniocal_add_gtest name area)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT area IN_LIST GONIOCAL_TEST_AREAS)
    message(FATAL_ERROR "goniocal_add_gtest(${name}): unknown area '${area}'")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  goniocal_warnings(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    GONIOCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" GONIOCAL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} TEST_PREFIX "${area}." DISCOVERY_MODE PRE_TEST
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${area};${ARG_LABELS}")
endfunction()

# goniocal_add_script_test(NAME AREA COMMAND...) for whole-program tests (CLI, emulator, QEMU).
function(goniocal_add_script_test name area)
  cmake_parse_arguments(ARG "" "TIMEOUT" "COMMAND;LABELS" ${ARGN})
  if(NOT area IN_LIST GONIOCAL_TEST_AREAS)
    message(FATAL_ERROR "goniocal_add_script_test(${name}): unknown area '${area}'")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_test(NAME ${area}.${name} COMMAND ${ARG_COMMAND})
  set_tests_properties(${area}.${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${area};${ARG_LABELS}")
endfunction()
