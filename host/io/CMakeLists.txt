add_library(goniocal_io STATIC atomic_file.cpp progress.cpp verbosity.cpp)
target_include_directories(goniocal_io PUBLIC ${PROJECT_SOURCE_DIR}/host)
goniocal_warnings(goniocal_io)
