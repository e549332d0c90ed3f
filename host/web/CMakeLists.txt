# web: the HTTP/1.1 server behind goniocal's pages (Debian's cpp-httplib), and the pages.
add_library(goniocal_web STATIC server.cpp)
target_include_directories(goniocal_web PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_web PUBLIC goniocal_io PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json Threads::Threads)
goniocal_warnings(goniocal_web)

# The pages (goniocal live's aim view, goniocal serve's and run --serve's run view) and their
# files (page/), which are compiled in.
file(GLOB _page_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/page/*)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/page_files.cpp
  COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/page -DOUT=${CMAKE_CURRENT_BINARY_DIR}/page_files.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake ${_page_files})
add_library(goniocal_web_pages STATIC page_response.cpp live_view.cpp run_view.cpp ${CMAKE_CURRENT_BINARY_DIR}/page_files.cpp)
target_link_libraries(goniocal_web_pages PUBLIC goniocal_web goniocal_camera goniocal_vision nlohmann_json::nlohmann_json
  PRIVATE goniocal_acquisition goniocal_imageio opencv_imgproc Threads::Threads)
goniocal_warnings(goniocal_web_pages)
