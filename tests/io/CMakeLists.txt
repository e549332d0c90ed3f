goniocal_add_gtest(io_tests io SOURCES sha256_test.cpp provenance_test.cpp atomic_file_test.cpp LIBS goniocal_io)
