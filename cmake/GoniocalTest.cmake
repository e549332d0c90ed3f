# goniocal_add_gtest(NAME AREA SOURCES... [LIBS ...] [TIMEOUT s] [LABELS ...] [RESOURCE_LOCK ...])
# Each test case becomes a CTest test named AREA.Suite.Case, so `ctest -R AREA` runs one area.
include(GoogleTest)
# Sanitizer builds run several times slower: their presets scale every test's TIMEOUT (never an
# assertion) by this factor.
set(GONIOCAL_TEST_TIMEOUT_SCALE 1 CACHE STRING "Factor applied to every test's TIMEOUT")
set(GONIOCAL_TEST_AREAS protocol firmware qemu emulator solver spot camera chessboard e2e resume flash fault fuzz link cli acquisition)

function(goniocal_add_gtest name area)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS;RESOURCE_LOCK" ${ARGN})
  if(NOT area IN_LIST GONIOCAL_TEST_AREAS)
    message(FATAL_ERROR "goniocal_add_gtest(${name}): unknown area '${area}'")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  math(EXPR ARG_TIMEOUT "${ARG_TIMEOUT} * ${GONIOCAL_TEST_TIMEOUT_SCALE}")
  add_executable(${name} ${ARG_SOURCES})
  goniocal_warnings(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    GONIOCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" GONIOCAL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(extra_properties)
  if(ARG_RESOURCE_LOCK)
    set(extra_properties RESOURCE_LOCK "${ARG_RESOURCE_LOCK}")
  endif()
  gtest_discover_tests(${name} TEST_PREFIX "${area}." DISCOVERY_MODE PRE_TEST
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${area};${ARG_LABELS}" ${extra_properties})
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
  math(EXPR ARG_TIMEOUT "${ARG_TIMEOUT} * ${GONIOCAL_TEST_TIMEOUT_SCALE}")
  add_test(NAME ${area}.${name} COMMAND ${ARG_COMMAND})
  set_tests_properties(${area}.${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${area};${ARG_LABELS}")
endfunction()
