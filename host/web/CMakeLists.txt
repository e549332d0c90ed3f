# web: the HTTP/1.1 server behind goniocal's pages (Debian's cpp-httplib), and the pages.
add_library(goniocal_web STATIC server.cpp)
target_include_directories(goniocal_web PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_web PUBLIC goniocal_io PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json Threads::Threads)
goniocal_warnings(goniocal_web)
