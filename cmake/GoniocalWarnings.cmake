# Warning flags for our own targets only (third-party headers come in as SYSTEM).
function(goniocal_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Wconversion -Wno-sign-conversion
    $<$<COMPILE_LANGUAGE:C>:-Wstrict-prototypes -Wmissing-prototypes>
    $<$<BOOL:${GONIOCAL_WERROR}>:-Werror>)
endfunction()
