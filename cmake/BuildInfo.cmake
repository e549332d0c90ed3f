# Script mode (cmake -P), run by the goniocal_build_info target on every build: writes
# OUTPUT from TEMPLATE with the git commit of SOURCE_DIR (and "-dirty" for uncommitted changes to
# tracked files), the build date (UTC; SOURCE_DATE_EPOCH when set) and the versions passed in.
# configure_file rewrites OUTPUT only when its text changes, so an unchanged commit rebuilds nothing.
find_package(Git QUIET)
set(GONIOCAL_GIT_COMMIT "unknown")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} -C ${SOURCE_DIR} rev-parse HEAD
    OUTPUT_VARIABLE commit RESULT_VARIABLE failed OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(NOT failed AND commit MATCHES "^[0-9a-f]+$")
    set(GONIOCAL_GIT_COMMIT ${commit})
    execute_process(COMMAND ${GIT_EXECUTABLE} -C ${SOURCE_DIR} status --porcelain --untracked-files=no
      OUTPUT_VARIABLE changes RESULT_VARIABLE failed ERROR_QUIET)
    if(NOT failed AND NOT changes STREQUAL "")
      string(APPEND GONIOCAL_GIT_COMMIT "-dirty")
    endif()
  endif()
endif()
string(TIMESTAMP GONIOCAL_BUILD_DATE "%Y-%m-%d" UTC)
configure_file(${TEMPLATE} ${OUTPUT} @ONLY)
