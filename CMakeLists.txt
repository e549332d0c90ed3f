cmake_minimum_required(VERSION 3.25)
project(goniocal VERSION 0.1.0 LANGUAGES C CXX)

# Two kinds of configure reach this tree:
#   host    (default): protocol, host library, CLI, firmware core + emulator, tests
#   stm32f4 (toolchain cmake/arm-none-eabi.cmake): protocol + the firmware image only
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(GONIOCAL_WERROR "Treat warnings as errors" OFF)
option(GONIOCAL_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(GONIOCAL_TESTS "Build the tests in tests/ (the package preset leaves them out)" ON)
option(GONIOCAL_BENCH "Build the benchmarks in bench/ (the sanitizer presets leave them out)" ON)
set(GONIOCAL_SANITIZE "" CACHE STRING "Sanitizers for the host build, e.g. address,undefined or thread")

# ccache, when installed: its cache lives outside the tree (~/.cache/ccache), keyed on paths relative
# to the source directory, so a fresh clone (CI) reuses what an earlier clone compiled.
option(GONIOCAL_CCACHE "Compile through ccache when it is installed" ON)
find_program(GONIOCAL_CCACHE_PROGRAM ccache)
if(GONIOCAL_CCACHE AND GONIOCAL_CCACHE_PROGRAM AND NOT CMAKE_C_COMPILER_LAUNCHER)
  # No sloppiness: a header edited while a build runs must not be cached under its new contents.
  set(_goniocal_launcher ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR} CCACHE_NOHASHDIR=1
      ${GONIOCAL_CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${_goniocal_launcher})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${_goniocal_launcher})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)  # FHS install paths (packaging/CMakeLists.txt; goniocal flash's firmware directory)
include(GoniocalWarnings)

if(CMAKE_CROSSCOMPILING)
  add_subdirectory(protocol)
  add_subdirectory(firmware)
  return()
endif()

if(GONIOCAL_SANITIZE)
  add_compile_options(-fsanitize=${GONIOCAL_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${GONIOCAL_SANITIZE})
endif()

include(GoniocalDependencies)
enable_testing()
include(GoniocalTest)
include(GoniocalStaticChecks)

add_subdirectory(protocol)
add_subdirectory(firmware)
add_subdirectory(host)
add_subdirectory(packaging)  # cmake --install and the Debian packages (docs/packaging.md)
if(GONIOCAL_TESTS)
  add_subdirectory(tests)
endif()
if(GONIOCAL_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
