# Script mode (cmake -P), run on every build of the image: writes OUTPUT with the git commit of
# SOURCE_DIR (and "-dirty" for uncommitted changes to tracked files), rewriting it only when that
# changes. The image links against it (LINK_DEPENDS), so a new commit relinks and restamps the
# image: its version record's build id is the tree's, not that of the last commit that changed
# a firmware source (the packaged image's record says which commit it is).
find_package(Git QUIET)
set(id "unknown")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} -C ${SOURCE_DIR} describe --always --dirty --abbrev=9 --exclude=*
    OUTPUT_VARIABLE described RESULT_VARIABLE failed OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT failed)
    set(id ${described})
  endif()
endif()
set(old "")
if(EXISTS ${OUTPUT})
  file(READ ${OUTPUT} old)
endif()
if(NOT old STREQUAL "${id}\n")
  file(WRITE ${OUTPUT} "${id}\n")
endif()
