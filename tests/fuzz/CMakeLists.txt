# libFuzzer targets. The main build uses gcc; libFuzzer needs clang, so each target is compiled
# here by a custom command with clang (-fsanitize=fuzzer,address,undefined) from the same sources.
if(NOT GONIOCAL_FUZZ)
  return()
endif()
find_program(GONIOCAL_CLANG NAMES clang clang-14 REQUIRED)

set(protocol_sources
  ${PROJECT_SOURCE_DIR}/protocol/src/crc32.c
  ${PROJECT_SOURCE_DIR}/protocol/src/cobs.c
  ${PROJECT_SOURCE_DIR}/protocol/src/frame.c
  ${PROJECT_SOURCE_DIR}/protocol/src/messages.c
  ${PROJECT_SOURCE_DIR}/protocol/src/link.c)
set(fuzzer ${CMAKE_CURRENT_BINARY_DIR}/protocol_decoder_fuzz)
add_custom_command(OUTPUT ${fuzzer}
  COMMAND ${GONIOCAL_CLANG} -std=c99 -g -O1 -fsanitize=fuzzer,address,undefined
          -fno-sanitize-recover=all -Wall -Wextra -Werror
          -I${PROJECT_SOURCE_DIR}/protocol/include
          ${CMAKE_CURRENT_SOURCE_DIR}/protocol_decoder_fuzz.c ${protocol_sources} -o ${fuzzer}
  DEPENDS protocol_decoder_fuzz.c ${protocol_sources}
  COMMENT "clang libFuzzer target protocol_decoder_fuzz"
  VERBATIM)
add_custom_target(fuzz_protocol_decoder ALL DEPENDS ${fuzzer})

# Bounded run in the suite: new inputs go to a scratch corpus in the build tree, the seeds stay.
set(scratch ${CMAKE_CURRENT_BINARY_DIR}/corpus_protocol_decoder)
goniocal_add_script_test(protocol_decoder fuzz
  COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
          sh -c "mkdir -p '${scratch}' && exec '${fuzzer}' -max_total_time=20 -rss_limit_mb=1024 -print_final_stats=1 '${scratch}' '${CMAKE_CURRENT_SOURCE_DIR}/corpus'"
  TIMEOUT 90)
