# Every host dependency, found once, from Debian 12 packages (tools/setup installs them).
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
# OpenCV_LIBS leaves imgcodecs out: Debian's build of it links GDAL and ~114 more shared libraries
# (~0.2 s at every start). Images are read and written by host/imageio (libpng, libtiff); tests
# that check it against OpenCV name opencv_imgcodecs themselves.
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc calib3d features2d aruco)
find_package(PNG REQUIRED)
find_package(TIFF REQUIRED)
find_package(JPEG REQUIRED)
find_package(GTest REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
pkg_check_modules(SERIALPORT REQUIRED IMPORTED_TARGET libserialport)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # host/web

find_program(ARM_NONE_EABI_GCC arm-none-eabi-gcc)
find_program(QEMU_SYSTEM_ARM qemu-system-arm)
find_program(STM32FLASH stm32flash)
