# Third-party dependencies, all Debian 12 packages (scripts/setup installs them).
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(tl-expected REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(PNG REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(CURL REQUIRED)
find_package(CLI11 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(mujoco REQUIRED)
find_package(fcl REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# FFmpeg 5.1 (libavcodec-dev libavformat-dev libavutil-dev libswscale-dev): WebM videos
pkg_check_modules(FFMPEG REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)

# OMPL 1.5.2 exports variables, not a target, and its pkg-config file is broken on Debian 12:
# wrap them in an imported target. OMPL_LIBRARIES also names the unversioned boost .so files
# that only the boost -dev packages install (absent on our machines); libompl.so records its
# boost libraries itself, so rb::ompl carries OMPL's own library and include directory only.
find_package(ompl REQUIRED)
if(NOT TARGET rb::ompl)
  list(GET OMPL_LIBRARIES 0 RB_OMPL_LIBRARY)
  add_library(rb::ompl INTERFACE IMPORTED)
  target_include_directories(rb::ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(rb::ompl INTERFACE ${RB_OMPL_LIBRARY})
endif()

# header-only libraries without a CMake package
find_path(RB_MUSTACHE_INCLUDE kainjow/mustache.hpp REQUIRED)
find_path(RB_HTTPLIB_INCLUDE httplib.h REQUIRED)

if(RB_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(RB_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
