# goniocal_add_gtest(NAME AREA SOURCES... [LIBS ...] [TIMEOUT s] [LABELS ...] [RESOURCE_LOCK ...] [OWN_NETWORK])
# Each test case becomes a CTest test named AREA.Suite.Case, so `ctest -R AREA` runs one area.
# OWN_NETWORK: the test serves GigE Vision (a fake or emulated camera owns 127.0.0.1:3956). Where
# `unshare --net` works (root), each such test runs in a network namespace of its own
# (tests/support/own_network: a fresh loopback and nothing else), so they run in parallel;
# elsewhere (a user's workstation) they share the machine's loopback and CTest serialises them
# with RESOURCE_LOCK aravis_gige_loopback (across ctest runs the emulated camera's flock does).
include(GoogleTest)
# Sanitizer builds run several times slower: their presets scale every test's TIMEOUT (never an
# assertion) by this factor.
set(GONIOCAL_TEST_TIMEOUT_SCALE 1 CACHE STRING "Factor applied to every test's TIMEOUT")
if(NOT DEFINED GONIOCAL_TEST_NETNS)
  execute_process(COMMAND ${PROJECT_SOURCE_DIR}/tests/support/own_network true
                  RESULT_VARIABLE _goniocal_netns OUTPUT_QUIET ERROR_QUIET)
  if(_goniocal_netns EQUAL 0)
    set(_goniocal_netns ON)
  else()
    set(_goniocal_netns OFF)
  endif()
  set(GONIOCAL_TEST_NETNS ${_goniocal_netns} CACHE BOOL
      "Run OWN_NETWORK tests in network namespaces of their own (needs unshare --net, i.e. root)")
endif()
set(GONIOCAL_OWN_NETWORK ${PROJECT_SOURCE_DIR}/tests/support/own_network)

set(GONIOCAL_TEST_AREAS protocol firmware qemu emulator solver spot camera chessboard e2e resume flash fault fuzz link rig cli acquisition io model packaging web report)

function(goniocal_add_gtest name area)
  cmake_parse_arguments(ARG "OWN_NETWORK" "TIMEOUT" "SOURCES;LIBS;LABELS;RESOURCE_LOCK" ${ARGN})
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
  if(ARG_OWN_NETWORK)
    if(GONIOCAL_TEST_NETNS)
      # gtest_discover_tests runs discovery and every case through the target's emulator.
      set_property(TARGET ${name} PROPERTY CROSSCOMPILING_EMULATOR ${GONIOCAL_OWN_NETWORK})
    else()
      list(APPEND ARG_RESOURCE_LOCK aravis_gige_loopback)
    endif()
  endif()
  if(ARG_RESOURCE_LOCK)
    set(extra_properties RESOURCE_LOCK "${ARG_RESOURCE_LOCK}")
  endif()
  gtest_discover_tests(${name} TEST_PREFIX "${area}." DISCOVERY_MODE PRE_TEST
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${area};${ARG_LABELS}" ${extra_properties})
endfunction()

# goniocal_add_script_test(NAME AREA COMMAND...) for whole-program tests (CLI, emulator, QEMU).
function(goniocal_add_script_test name area)
  cmake_parse_arguments(ARG "OWN_NETWORK" "TIMEOUT" "COMMAND;LABELS" ${ARGN})
  if(NOT area IN_LIST GONIOCAL_TEST_AREAS)
    message(FATAL_ERROR "goniocal_add_script_test(${name}): unknown area '${area}'")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  math(EXPR ARG_TIMEOUT "${ARG_TIMEOUT} * ${GONIOCAL_TEST_TIMEOUT_SCALE}")
  if(ARG_OWN_NETWORK AND GONIOCAL_TEST_NETNS)
    list(GET ARG_COMMAND 0 program)
    if(TARGET ${program})
      list(POP_FRONT ARG_COMMAND)
      list(PREPEND ARG_COMMAND $<TARGET_FILE:${program}>)
    endif()
    list(PREPEND ARG_COMMAND ${GONIOCAL_OWN_NETWORK})
  endif()
  add_test(NAME ${area}.${name} COMMAND ${ARG_COMMAND})
  set_tests_properties(${area}.${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${area};${ARG_LABELS}")
  if(ARG_OWN_NETWORK AND NOT GONIOCAL_TEST_NETNS)
    set_tests_properties(${area}.${name} PROPERTIES RESOURCE_LOCK aravis_gige_loopback)
  endif()
endfunction()
