# Seeing the rig (issue 18): `goniocal camera grab`, the web server, `goniocal live` in a browser.
goniocal_add_gtest(web_grab_tests web SOURCES grab_test.cpp
  LIBS goniocal_test_support goniocal_imageio goniocal_vision)
target_compile_definitions(web_grab_tests PRIVATE GONIOCAL_EXE="$<TARGET_FILE:goniocal>")
add_dependencies(web_grab_tests goniocal)

# The same against Aravis's fake GigE camera in this process (it owns 127.0.0.1:3956: OWN_NETWORK).
goniocal_add_gtest(web_grab_gige_tests web SOURCES grab_gige_test.cpp
  LIBS goniocal_test_support goniocal_camera goniocal_imageio goniocal_vision PkgConfig::ARAVIS TIMEOUT 120 OWN_NETWORK)
target_include_directories(web_grab_gige_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(web_grab_gige_tests PRIVATE GONIOCAL_EXE="$<TARGET_FILE:goniocal>")
add_dependencies(web_grab_gige_tests goniocal)

# The HTTP server over real loopback sockets: routes, token and CSRF rules, every bad request a 4xx.
goniocal_add_gtest(web_server_tests web SOURCES server_test.cpp LIBS goniocal_web nlohmann_json::nlohmann_json)

# goniocal live against the replay camera: the JSON API, the POST rules, the page in headless Chromium.
goniocal_add_gtest(web_live_tests web SOURCES live_test.cpp
  LIBS goniocal_test_support goniocal_imageio goniocal_vision nlohmann_json::nlohmann_json TIMEOUT 60)
target_compile_definitions(web_live_tests PRIVATE GONIOCAL_EXE="$<TARGET_FILE:goniocal>")
add_dependencies(web_live_tests goniocal)

# goniocal serve on a run directory made here, and goniocal run --serve against the emulated rig
# (its camera owns 127.0.0.1:3956: OWN_NETWORK): the API, the files refused, the page in Chromium.
goniocal_add_gtest(web_serve_tests web SOURCES serve_test.cpp
  LIBS goniocal_test_support goniocal_acquisition goniocal_imageio nlohmann_json::nlohmann_json TIMEOUT 120 OWN_NETWORK)
target_include_directories(web_serve_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/e2e)
target_compile_definitions(web_serve_tests PRIVATE GONIOCAL_EXE="$<TARGET_FILE:goniocal>" GONIOCAL_CLI="$<TARGET_FILE:goniocal>"
  GONIOCAL_RIG_EMULATOR="$<TARGET_FILE:goniocal-rig-emulator>")
add_dependencies(web_serve_tests goniocal goniocal-rig-emulator)
