# transport: serial ports (libserialport), pseudo-terminals (termios), TCP.
add_library(goniocal_transport STATIC
  fd_transport.cpp
  open_transport.cpp
  pty_port.cpp
  rig_ports.cpp
  serial_port.cpp
  tcp_port.cpp)
target_include_directories(goniocal_transport PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_link_libraries(goniocal_transport PUBLIC goniocal_io PRIVATE PkgConfig::SERIALPORT)
goniocal_warnings(goniocal_transport)
