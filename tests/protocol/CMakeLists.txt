# Protocol library tests: vectors on both sides (C and C++), frames, the link endpoint.
add_executable(protocol_vectors_c vectors_c.c)
target_link_libraries(protocol_vectors_c PRIVATE goniocal_protocol)
goniocal_warnings(protocol_vectors_c)
goniocal_add_script_test(vectors_c protocol
  COMMAND $<TARGET_FILE:protocol_vectors_c> ${PROJECT_SOURCE_DIR}/protocol/vectors/frames.txt TIMEOUT 30)

goniocal_add_gtest(protocol_test protocol
  SOURCES frame_test.cpp link_test.cpp vectors_test.cpp params_test.cpp
  LIBS goniocal_protocol nlohmann_json::nlohmann_json)

# SPEC.md's message tables are generated from the C table and must be current.
goniocal_add_script_test(spec_tables_current protocol
  COMMAND $<TARGET_FILE:print_spec_tables> --check ${PROJECT_SOURCE_DIR}/protocol/SPEC.md TIMEOUT 30)
