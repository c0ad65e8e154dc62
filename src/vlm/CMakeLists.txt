# Debian's cpp-httplib is a compiled library whose header must see the same feature macros it
# was built with (OpenSSL, zlib, brotli change the layout of httplib::Request): take them from
# its pkg-config file.
pkg_check_modules(RB_CPP_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

rb_module(vlm
  SOURCES
    answer.cc
    cassette.cc
    client.cc
    config.cc
    http_backend.cc
    lexicon.cc
    perfect_model.cc
    pixel_calibration.cc
    pixel_model.cc
    pixel_vision.cc
    prompts.cc
    synthetic.cc
    synthetic_grip.cc
    synthetic_profile.cc
    throttle.cc
    types.cc
    wire.cc
  PUBLIC_DEPS
    rb::common
    nlohmann_json::nlohmann_json
  PRIVATE_DEPS
    CURL::libcurl
    Threads::Threads
    opencv_core
    opencv_imgproc
)
target_include_directories(rb_vlm SYSTEM PRIVATE ${RB_MUSTACHE_INCLUDE})

# the loopback server (loopback_server.h): test support and `replanbench vlm serve` only, so
# that cpp-httplib stays out of every other user of rb_vlm
rb_module(vlm_loopback
  SOURCES
    loopback_server.cc
  PUBLIC_DEPS
    rb::vlm
  PRIVATE_DEPS
    PkgConfig::RB_CPP_HTTPLIB
    Threads::Threads
)
