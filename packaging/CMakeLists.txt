# Installing goniocal (cmake --install, FHS paths from GNUInstallDirs) and its two Debian packages
# (CPack's DEB generator; docs/packaging.md):
#   goniocal_VERSION_ARCH.deb          the CLI, the emulators, man pages, bash completion, docs,
#                                      the udev rule and the systemd units   (component goniocal)
#   goniocal-firmware_VERSION_all.deb  the STM32F405 image (.elf, .bin, .hex, its version record)
#                                      under /usr/share/goniocal/firmware/   (component firmware)
#   cmake --build --preset host --target package      (or: cd build/host && cpack)
#   cmake --install build/host --prefix /opt/goniocal [--component goniocal|firmware]
# Installed paths are relative to the prefix except the udev rules and the systemd units, which
# go where Debian 12's udev and systemd read them when the prefix is /usr.
include(GNUInstallDirs)

set(GONIOCAL_PACKAGE_MAINTAINER "goniocal maintainers <maintainers@goniocal.invalid>" CACHE STRING
    "The Maintainer field of the Debian packages")
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(_udev_default /lib/udev/rules.d)
  set(_system_units_default /lib/systemd/system)
  set(_user_units_default /usr/lib/systemd/user)
else()
  set(_udev_default ${CMAKE_INSTALL_LIBDIR}/udev/rules.d)
  set(_system_units_default ${CMAKE_INSTALL_LIBDIR}/systemd/system)
  set(_user_units_default ${CMAKE_INSTALL_LIBDIR}/systemd/user)
endif()
set(GONIOCAL_UDEV_RULES_DIR ${_udev_default} CACHE STRING "Where the udev rule is installed")
set(GONIOCAL_SYSTEMD_SYSTEM_UNIT_DIR ${_system_units_default} CACHE STRING "Where the system units are installed")
set(GONIOCAL_SYSTEMD_USER_UNIT_DIR ${_user_units_default} CACHE STRING "Where the user units are installed")

# --- component goniocal ---------------------------------------------------------------------------
install(TARGETS goniocal goniocal-rig-emulator goniocal-emulator
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT goniocal)
set(_doc_dir ${CMAKE_INSTALL_DOCDIR})  # share/doc/goniocal
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${_doc_dir} COMPONENT goniocal)
file(GLOB _docs ${PROJECT_SOURCE_DIR}/docs/*.md)
install(FILES ${_docs} DESTINATION ${_doc_dir} COMPONENT goniocal)

# Manual pages (packaging/man_pages.sh: help2man over every command's --help) and the bash
# completion (`goniocal completion bash`), both made from the built programs, never kept by hand.
find_program(GONIOCAL_HELP2MAN help2man)
set(_man_dir ${CMAKE_CURRENT_BINARY_DIR}/man)
if(GONIOCAL_HELP2MAN)
  add_custom_command(OUTPUT ${_man_dir}/goniocal.1.gz
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/man_pages.sh ${PROJECT_VERSION} ${_man_dir}
            $<TARGET_FILE:goniocal> $<TARGET_FILE:goniocal-emulator> $<TARGET_FILE:goniocal-rig-emulator>
    DEPENDS goniocal goniocal-emulator goniocal-rig-emulator ${CMAKE_CURRENT_SOURCE_DIR}/man_pages.sh
    COMMENT "Writing the manual pages from every command's --help (help2man)"
    VERBATIM)
  add_custom_target(goniocal_man_pages ALL DEPENDS ${_man_dir}/goniocal.1.gz)
  install(DIRECTORY ${_man_dir}/ DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT goniocal
          FILES_MATCHING PATTERN "*.1.gz")
else()
  message(STATUS "packaging: help2man not found (tools/setup installs it): no manual pages")
endif()
set(_completion ${CMAKE_CURRENT_BINARY_DIR}/completion/goniocal)
add_custom_command(OUTPUT ${_completion}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/completion
  COMMAND $<TARGET_FILE:goniocal> completion bash > ${_completion}.partial
  COMMAND ${CMAKE_COMMAND} -E rename ${_completion}.partial ${_completion}
  DEPENDS goniocal
  COMMENT "Writing the bash completion from the command-line definition"
  VERBATIM)
add_custom_target(goniocal_bash_completion ALL DEPENDS ${_completion})
install(FILES ${_completion} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions COMPONENT goniocal)

# The udev rule (the rig's /dev/goniocal-rig-SERIAL) and the systemd units of an overnight run.
install(FILES udev/60-goniocal-rig.rules DESTINATION ${GONIOCAL_UDEV_RULES_DIR} COMPONENT goniocal)
install(FILES systemd/goniocal-run@.service DESTINATION ${GONIOCAL_SYSTEMD_SYSTEM_UNIT_DIR} COMPONENT goniocal)
install(FILES systemd/goniocal-run@.user.service DESTINATION ${GONIOCAL_SYSTEMD_USER_UNIT_DIR}
        RENAME goniocal-run@.service COMPONENT goniocal)

# Debian's copyright file and a gzip -9n changelog in each package's doc directory. The changelog
# is kept by hand; its newest entry must be this version.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/debian/changelog _changelog_top LIMIT_COUNT 1)
if(NOT _changelog_top MATCHES "^goniocal \\(${PROJECT_VERSION}\\) ")
  message(FATAL_ERROR "packaging/debian/changelog starts with '${_changelog_top}': add an entry for "
                      "goniocal ${PROJECT_VERSION} (the project's version) on top")
endif()
find_program(GONIOCAL_GZIP gzip REQUIRED)
set(_debian_out ${CMAKE_CURRENT_BINARY_DIR}/debian)
add_custom_command(OUTPUT ${_debian_out}/changelog.gz
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_debian_out}
  COMMAND ${GONIOCAL_GZIP} -9n -c ${CMAKE_CURRENT_SOURCE_DIR}/debian/changelog > ${_debian_out}/changelog.gz
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/debian/changelog
  COMMENT "Compressing the Debian changelog"
  VERBATIM)
add_custom_target(goniocal_debian_changelog ALL DEPENDS ${_debian_out}/changelog.gz)
foreach(component goniocal firmware)
  set(package goniocal)
  if(component STREQUAL "firmware")
    set(package goniocal-firmware)
  endif()
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/debian/copyright ${_debian_out}/changelog.gz
          DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/${package} COMPONENT ${component})
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/debian/${package}.lintian-overrides
          DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/lintian/overrides RENAME ${package} COMPONENT ${component})
endforeach()

# --- component firmware ---------------------------------------------------------------------------
# The image the host build cross-compiles (firmware/port/stm32f4/from_host.cmake); `goniocal flash`
# looks for it here when given no image (host/cli/flash_commands.cpp).
get_property(_fw_elf GLOBAL PROPERTY GONIOCAL_STM32F4_ELF)
get_property(_fw_bin GLOBAL PROPERTY GONIOCAL_STM32F4_BIN)
if(_fw_elf)
  string(REGEX REPLACE "\\.elf$" ".hex" _fw_hex ${_fw_elf})
  string(REGEX REPLACE "\\.elf$" ".json" _fw_record ${_fw_elf})
  install(FILES ${_fw_elf} ${_fw_bin} ${_fw_hex} ${_fw_record}
          DESTINATION ${CMAKE_INSTALL_DATADIR}/goniocal/firmware COMPONENT firmware)
else()
  message(STATUS "packaging: no firmware image (arm-none-eabi-gcc missing): goniocal-firmware stays empty")
endif()

# --- CPack: one .deb per component ----------------------------------------------------------------
set(CPACK_PACKAGE_NAME goniocal)
set(CPACK_PACKAGE_VENDOR "goniocal")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT ${GONIOCAL_PACKAGE_MAINTAINER})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL goniocal firmware)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # NAME_VERSION_ARCH.deb
set(CPACK_DEBIAN_PACKAGE_MAINTAINER ${GONIOCAL_PACKAGE_MAINTAINER})
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS OFF)
set(CPACK_DEBIAN_COMPRESSION_TYPE xz)
# The descriptions below: first line the synopsis; CPack indents the rest and writes an empty line
# as Debian's " .".

set(CPACK_DEBIAN_GONIOCAL_PACKAGE_NAME goniocal)
set(CPACK_DEBIAN_GONIOCAL_PACKAGE_SHLIBDEPS ON)  # Depends computed by dpkg-shlibdeps
set(CPACK_DEBIAN_GONIOCAL_PACKAGE_RECOMMENDS "goniocal-firmware (= ${PROJECT_VERSION})")
set(CPACK_DEBIAN_GONIOCAL_PACKAGE_SUGGESTS "stm32flash")
set(CPACK_DEBIAN_GONIOCAL_DESCRIPTION
"camera calibration on a two-axis rotary table
goniocal calibrates measuring cameras on a precise two-axis rotary table: the
rig controller steps the table through a grid of angles and hardware-triggers
the camera; goniocal centroids the image of one fixed LED, journals every
observation and solves the camera's intrinsics, the table-to-camera rotation
and the LED direction. It also calibrates from an improved chessboard and
flashes the rig controller.

This package holds the goniocal command line with its manual pages and bash
completion, the emulated rig (goniocal-rig-emulator, goniocal-emulator), the
udev rule that names the rig's serial port /dev/goniocal-rig, and the
systemd units for an overnight run (goniocal-run@.service).")

set(CPACK_DEBIAN_FIRMWARE_PACKAGE_NAME goniocal-firmware)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_ARCHITECTURE all)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_SECTION electronics)
set(CPACK_DEBIAN_FIRMWARE_DESCRIPTION
"firmware image of the goniocal rig controller (STM32F405)
The rig controller firmware of goniocal, built for the STM32F405 board
goniocal-f405, as ELF, raw binary and Intel HEX, each carrying the image's
version record, and that record as JSON. 'goniocal flash' finds this image
when it is given none.")

set(CPACK_COMPONENT_GONIOCAL_DISPLAY_NAME "goniocal")
set(CPACK_COMPONENT_FIRMWARE_DISPLAY_NAME "goniocal firmware")
include(CPack)
