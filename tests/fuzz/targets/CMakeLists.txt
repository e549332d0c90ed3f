# The libFuzzer targets, as a project of their own configured with clang (the main build uses
# gcc; libFuzzer and its coverage instrumentation need clang). tests/fuzz/CMakeLists.txt builds
# this project as an external project and runs each target for a bounded time in CTest.
#
# Each target compiles exactly the product sources it exercises (listed below) with
# -fsanitize=fuzzer-no-link,address,undefined, so coverage and the sanitizers reach into them;
# the prebuilt system libraries (OpenCV, the C++ runtime) are linked as they are.
cmake_minimum_required(VERSION 3.25)
project(goniocal_fuzz LANGUAGES C CXX)

if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang" OR NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (configure with CMAKE_C_COMPILER=clang)")
endif()
set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
option(GONIOCAL_WERROR "Treat warnings in the fuzz targets as errors" OFF)

get_filename_component(src "${CMAKE_CURRENT_SOURCE_DIR}/../../.." ABSOLUTE)
set(fuzz_dir ${src}/tests/fuzz)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc calib3d features2d aruco)
find_package(PNG REQUIRED)
find_package(TIFF REQUIRED)
find_package(JPEG REQUIRED)
if(NOT GONIOCAL_FUZZ_fw_core_SOURCES OR NOT GONIOCAL_FUZZ_protocol_SOURCES OR NOT GONIOCAL_FUZZ_vision_SOURCES OR NOT GONIOCAL_FUZZ_chessboard_SOURCES OR NOT GONIOCAL_FUZZ_transport_SOURCES)
  message(FATAL_ERROR "configure through the main build (GONIOCAL_FUZZ=ON): it passes the module sources")
endif()
find_package(nlohmann_json 3.11 REQUIRED)

set(sanitize -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
add_compile_options(-g -O1 ${sanitize} -fsanitize=fuzzer-no-link)
add_link_options(${sanitize})
# OpenCV and Eigen headers are not ours: keep their warnings out.
include_directories(SYSTEM ${OpenCV_INCLUDE_DIRS})

# One library per product module part a target needs, compiled once and shared.
add_library(fz_protocol OBJECT ${GONIOCAL_FUZZ_protocol_SOURCES})
target_include_directories(fz_protocol PUBLIC ${src}/protocol/include)

add_library(fz_firmware OBJECT ${GONIOCAL_FUZZ_fw_core_SOURCES})
target_include_directories(fz_firmware PUBLIC ${src}/firmware/include ${src}/firmware/core
                           ${src}/firmware/port/sim)
target_link_libraries(fz_firmware PUBLIC fz_protocol)
# The simulated board and plant the firmware runs on are not what is fuzzed, but they run every
# 0.1 ms step tick of up to 6 s of virtual time per input: without coverage instrumentation
# (ASan and UBSan kept) firmware_dispatch runs several times faster (docs/RELIABILITY.md).
add_library(fz_sim_board OBJECT ${src}/firmware/port/sim/plant.c ${src}/firmware/port/sim/board.c)
target_include_directories(fz_sim_board PUBLIC ${src}/firmware/include ${src}/firmware/core ${src}/firmware/port/sim)
target_link_libraries(fz_sim_board PUBLIC fz_protocol)
target_compile_options(fz_sim_board PRIVATE -fno-sanitize=fuzzer-no-link)

# io and imageio: every source the main build lists for them (passed in by tests/fuzz/CMakeLists.txt,
# as for the image modules below), so a new file there cannot break this build.
add_library(fz_io STATIC ${GONIOCAL_FUZZ_io_SOURCES})
target_include_directories(fz_io PUBLIC ${src}/host)
target_include_directories(fz_io PRIVATE ${GONIOCAL_FUZZ_io_GENERATED})

# The image file codec (libpng, libtiff, PGM by hand), which the image loaders below call.
add_library(fz_imageio STATIC ${GONIOCAL_FUZZ_imageio_SOURCES})
target_link_libraries(fz_imageio PUBLIC fz_io ${OpenCV_LIBS} PNG::PNG TIFF::TIFF JPEG::JPEG)

# The image modules: every source the main build lists for them (passed in by
# tests/fuzz/CMakeLists.txt), as static libraries, so a target links only what it uses.
add_library(fz_vision STATIC ${GONIOCAL_FUZZ_vision_SOURCES})
target_link_libraries(fz_vision PUBLIC fz_io fz_imageio Eigen3::Eigen ${OpenCV_LIBS})

add_library(fz_chessboard STATIC ${GONIOCAL_FUZZ_chessboard_SOURCES})
target_link_libraries(fz_chessboard PUBLIC fz_io fz_imageio fz_vision nlohmann_json::nlohmann_json Eigen3::Eigen ${OpenCV_LIBS})

# goniocal_fuzzer(NAME SOURCE [LIBS...]): the executable NAME_fuzz from tests/fuzz/SOURCE.
function(goniocal_fuzzer name source)
  add_executable(${name}_fuzz ${fuzz_dir}/${source})
  target_compile_options(${name}_fuzz PRIVATE -Wall -Wextra -Wshadow $<$<BOOL:${GONIOCAL_WERROR}>:-Werror>)
  target_link_libraries(${name}_fuzz PRIVATE ${ARGN})
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
endfunction()

goniocal_fuzzer(protocol_decoder protocol_decoder_fuzz.c fz_protocol)
goniocal_fuzzer(firmware_dispatch firmware_dispatch_fuzz.c fz_firmware fz_sim_board fz_protocol m)
goniocal_fuzzer(observations_csv observations_csv_fuzz.cpp fz_io Eigen3::Eigen)
target_sources(observations_csv_fuzz PRIVATE ${src}/host/calib/observations.cpp)
goniocal_fuzzer(plan plan_fuzz.cpp fz_io nlohmann_json::nlohmann_json)
target_sources(plan_fuzz PRIVATE ${src}/host/acquisition/plan.cpp)
goniocal_fuzzer(journal journal_fuzz.cpp fz_io fz_protocol nlohmann_json::nlohmann_json)
target_sources(journal_fuzz PRIVATE ${src}/host/acquisition/journal.cpp ${src}/host/acquisition/plan.cpp)
goniocal_fuzzer(result_json result_json_fuzz.cpp fz_io Eigen3::Eigen nlohmann_json::nlohmann_json)
target_sources(result_json_fuzz PRIVATE ${src}/host/calib/result.cpp)
goniocal_fuzzer(spot spot_fuzz.cpp fz_vision)
goniocal_fuzzer(image_file image_file_fuzz.cpp fz_vision fz_chessboard)
goniocal_fuzzer(chessboard chessboard_fuzz.cpp fz_chessboard)

# The emulator's input files: the scene (the reader alone, with the truth it makes) and the plant.
set(sim_includes ${src}/firmware/port/sim ${src}/firmware/include ${src}/firmware/core ${src}/protocol/include)
goniocal_fuzzer(scene scene_fuzz.cpp fz_chessboard nlohmann_json::nlohmann_json)
target_sources(scene_fuzz PRIVATE ${src}/host/emulation/scene.cpp ${src}/host/calib/simulate.cpp)
target_include_directories(scene_fuzz PRIVATE ${sim_includes})
goniocal_fuzzer(plant_config plant_config_fuzz.cpp fz_io nlohmann_json::nlohmann_json m)
target_sources(plant_config_fuzz PRIVATE ${src}/firmware/port/sim/plant_config.cpp ${src}/firmware/port/sim/plant.c)
target_include_directories(plant_config_fuzz PRIVATE ${sim_includes})

# `goniocal flash`: the image reader, and the AN3155 client with the flashing sequence over an
# in-memory line (the transport sources for the Transport base class; libserialport for them).
find_package(PkgConfig REQUIRED)
pkg_check_modules(SERIALPORT REQUIRED IMPORTED_TARGET libserialport)
goniocal_fuzzer(firmware_image firmware_image_fuzz.cpp fz_io fz_protocol)
target_sources(firmware_image_fuzz PRIVATE ${src}/host/flash/firmware_image.cpp)
add_library(fz_transport STATIC ${GONIOCAL_FUZZ_transport_SOURCES})
target_link_libraries(fz_transport PUBLIC fz_io PkgConfig::SERIALPORT)
goniocal_fuzzer(an3155 an3155_fuzz.cpp fz_transport fz_protocol)
target_sources(an3155_fuzz PRIVATE ${src}/host/flash/an3155.cpp ${src}/host/flash/flasher.cpp
               ${src}/host/flash/firmware_image.cpp)
target_include_directories(an3155_fuzz PRIVATE ${src}/tests/flash)
