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
    loopback_server.cc
    perfect_model.cc
    prompts.cc
    synthetic.cc
    throttle.cc
    types.cc
    wire.cc
  PUBLIC_DEPS
    rb::common
    nlohmann_json::nlohmann_json
  PRIVATE_DEPS
    CURL::libcurl
    PkgConfig::RB_CPP_HTTPLIB
    Threads::Threads
)
target_include_directories(rb_vlm SYSTEM PRIVATE ${RB_MUSTACHE_INCLUDE})
