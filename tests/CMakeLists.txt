# tests/<area>/ mirrors the source tree; every directory with a CMakeLists.txt is added.
if(GONIOCAL_SANITIZE)
  # GCC 12 at -O1 with sanitizers calls an engaged std::optional "maybe uninitialized" once a test
  # inlines the code reading it (camera/frame_id.h in camera_unit_tests); the ci build keeps it.
  add_compile_options(-Wno-maybe-uninitialized)
endif()
file(GLOB test_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT test_dirs)
foreach(dir IN LISTS test_dirs)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${dir} AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
