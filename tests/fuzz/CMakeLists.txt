# libFuzzer targets (tests/fuzz/*_fuzz.*). The main build uses gcc; libFuzzer and its coverage
# instrumentation need clang, so the targets are their own project (tests/fuzz/targets/), built
# here as an external project configured with clang, like the firmware image. Each target runs
# for a bounded time in CTest as fuzz.<target>, from its seed corpus (tests/fuzz/corpus/<target>/,
# never written) and a scratch corpus in the build tree that keeps what earlier runs found.
# tools/fuzz runs them for longer.
# What the fuzz targets found, replayed through the product's functions: part of every build.
goniocal_add_gtest(fuzz_regression_test fuzz SOURCES regression_test.cpp
  LIBS goniocal_acquisition goniocal_calib goniocal_emulation goniocal_emulator goniocal_flash goniocal_protocol
       goniocal_test_support nlohmann_json::nlohmann_json)
target_include_directories(fuzz_regression_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/flash)

if(NOT GONIOCAL_FUZZ)
  return()
endif()
find_program(GONIOCAL_CLANG NAMES clang clang-14 REQUIRED)
find_program(GONIOCAL_CLANGXX NAMES clang++ clang++-14 REQUIRED)

# Every target. In the suite each runs for GONIOCAL_FUZZ_SECONDS from its corpus (a smoke run:
# what fuzzing found is replayed by fuzz_regression_test, and tools/fuzz runs them for hours).
set(GONIOCAL_FUZZ_SECONDS 5 CACHE STRING "Bounded run time of each fuzz target in the suite, seconds")
set(GONIOCAL_FUZZ_TARGETS
  protocol_decoder firmware_dispatch observations_csv plan journal result_json
  spot image_file chessboard scene plant_config firmware_image an3155)

# The firmware core, protocol, io, image and transport modules change often (new files): the fuzz
# project compiles the sources the main build lists for them, as static libraries, so the link
# takes only what the targets use.
set(module_sources)
foreach(module fw_core protocol io imageio vision chessboard transport)
  get_target_property(dir goniocal_${module} SOURCE_DIR)
  get_target_property(files goniocal_${module} SOURCES)
  list(TRANSFORM files PREPEND ${dir}/)
  list(JOIN files "|" files)
  list(APPEND module_sources -DGONIOCAL_FUZZ_${module}_SOURCES=${files})
endforeach()

# io/build_info_values.h, which goniocal_io generates in its binary directory (host/io/CMakeLists.txt).
get_target_property(io_binary_dir goniocal_io BINARY_DIR)
list(APPEND module_sources -DGONIOCAL_FUZZ_io_GENERATED=${io_binary_dir}/generated)

include(ExternalProject)
# The outer build's compiler launcher (ccache, see the top-level CMakeLists.txt) for the clang build too.
set(fuzz_launcher)
if(CMAKE_CXX_COMPILER_LAUNCHER)
  list(JOIN CMAKE_CXX_COMPILER_LAUNCHER "|" launcher)
  set(fuzz_launcher -DCMAKE_C_COMPILER_LAUNCHER=${launcher} -DCMAKE_CXX_COMPILER_LAUNCHER=${launcher})
endif()
set(fuzz_binary_dir ${CMAKE_BINARY_DIR}/fuzz-clang)
set(fuzz_binaries)
foreach(target IN LISTS GONIOCAL_FUZZ_TARGETS)
  list(APPEND fuzz_binaries ${fuzz_binary_dir}/${target}_fuzz)
endforeach()
ExternalProject_Add(goniocal_fuzz_targets
  SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/targets
  BINARY_DIR ${fuzz_binary_dir}
  CMAKE_ARGS
    -G Ninja
    -DCMAKE_C_COMPILER=${GONIOCAL_CLANG}
    -DCMAKE_CXX_COMPILER=${GONIOCAL_CLANGXX}
    -DCMAKE_BUILD_TYPE=RelWithDebInfo
    "-DCMAKE_C_FLAGS_RELWITHDEBINFO=${CMAKE_C_FLAGS_RELWITHDEBINFO}"
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=${CMAKE_CXX_FLAGS_RELWITHDEBINFO}"
    ${fuzz_launcher}
    -DGONIOCAL_WERROR=${GONIOCAL_WERROR}
    ${module_sources}
  LIST_SEPARATOR |
  BUILD_COMMAND ${CMAKE_COMMAND} --build ${fuzz_binary_dir} -j2
  BUILD_ALWAYS ON  # the inner build decides what is out of date
  INSTALL_COMMAND ""
  BUILD_BYPRODUCTS ${fuzz_binaries}
  USES_TERMINAL_BUILD ON)  # keeps the nested -j2 build out of the outer one's way
add_dependencies(goniocal_fuzz_targets goniocal_build_info)

foreach(target IN LISTS GONIOCAL_FUZZ_TARGETS)
  set(seconds ${GONIOCAL_FUZZ_SECONDS})
  set(scratch ${CMAKE_CURRENT_BINARY_DIR}/corpus_${target})
  # -timeout: one input running longer than this is a hang and fails the test.
  goniocal_add_script_test(${target} fuzz
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
            sh -c "mkdir -p '${scratch}' && exec '${fuzz_binary_dir}/${target}_fuzz' -max_total_time=${seconds} -timeout=10 -rss_limit_mb=1024 -print_final_stats=1 -artifact_prefix='${CMAKE_CURRENT_BINARY_DIR}/${target}-' '${scratch}' '${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}'"
    TIMEOUT 120)
endforeach()
