# The image budget and its check, run by the firmware build (post-link) and by the CTest
# firmware.image_size on the same .elf:
#   cmake -DELF=image.elf -DSIZE_TOOL=arm-none-eabi-size -P check_image_size.cmake
set(FLASH_BUDGET_BYTES 65536)  # 64 KiB: sectors 0..3
set(RAM_BUDGET_BYTES 16384)    # 16 KiB

foreach(var ELF SIZE_TOOL)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_image_size.cmake: -D${var}=... is required")
  endif()
endforeach()
if(NOT EXISTS "${ELF}")
  message(FATAL_ERROR "check_image_size.cmake: no image at ${ELF}")
endif()

execute_process(COMMAND "${SIZE_TOOL}" -A -d "${ELF}"
  OUTPUT_VARIABLE size_output RESULT_VARIABLE size_result ERROR_VARIABLE size_error)
if(NOT size_result EQUAL 0)
  message(FATAL_ERROR "check_image_size.cmake: ${SIZE_TOOL} failed on ${ELF}: ${size_error}")
endif()

# Per section (sysv format: name size address). Flash use is the span from the image base to the
# end of the last flash section (alignment gaps occupy flash too) plus the flash copy of .data;
# RAM use is every section placed in SRAM or CCM: .data, .bss, .noinit and the reserved stack.
set(FLASH_BASE 134217728)  # 0x08000000
set(FLASH_END 135266304)   # 0x08100000
set(flash_end ${FLASH_BASE})
set(data 0)
set(ram 0)
set(ram_sections "")
string(REPLACE "\n" ";" lines "${size_output}")
foreach(line IN LISTS lines)
  if(NOT line MATCHES "^(\\.[A-Za-z0-9_.]+)[ \t]+([0-9]+)[ \t]+([0-9]+)")
    continue()
  endif()
  set(section ${CMAKE_MATCH_1})
  set(size ${CMAKE_MATCH_2})
  set(address ${CMAKE_MATCH_3})
  if(address GREATER_EQUAL FLASH_BASE AND address LESS FLASH_END)
    math(EXPR end "${address} + ${size}")
    if(end GREATER flash_end)
      set(flash_end ${end})
    endif()
  elseif((address GREATER_EQUAL 536870912 AND address LESS 537001984)      # SRAM 0x20000000+128K
      OR (address GREATER_EQUAL 268435456 AND address LESS 268500992))     # CCM  0x10000000+64K
    math(EXPR ram "${ram} + ${size}")
    string(APPEND ram_sections " ${section} ${size}")
    if(section STREQUAL ".data")
      set(data ${size})
    endif()
  endif()
endforeach()
if(flash_end EQUAL FLASH_BASE)
  message(FATAL_ERROR "check_image_size.cmake: no flash sections in ${ELF}:\n${size_output}")
endif()
math(EXPR flash "${flash_end} - ${FLASH_BASE} + ${data}")
math(EXPR flash_permille "${flash} * 1000 / ${FLASH_BUDGET_BYTES}")
math(EXPR ram_permille "${ram} * 1000 / ${RAM_BUDGET_BYTES}")

function(percent permille out)
  math(EXPR whole "${permille} / 10")
  math(EXPR tenth "${permille} % 10")
  set(${out} "${whole}.${tenth}%" PARENT_SCOPE)
endfunction()
percent(${flash_permille} flash_percent)
percent(${ram_permille} ram_percent)

get_filename_component(name "${ELF}" NAME)
message(STATUS "${name}: flash ${flash} of ${FLASH_BUDGET_BYTES} bytes (${flash_percent}), "
               "RAM ${ram} of ${RAM_BUDGET_BYTES} bytes (${ram_percent}) "
               "[RAM:${ram_sections}]")
if(flash GREATER FLASH_BUDGET_BYTES)
  message(FATAL_ERROR "${name}: flash use ${flash} bytes exceeds the budget of ${FLASH_BUDGET_BYTES}")
endif()
if(ram GREATER RAM_BUDGET_BYTES)
  message(FATAL_ERROR "${name}: RAM use ${ram} bytes exceeds the budget of ${RAM_BUDGET_BYTES}")
endif()
