rb_module(common
  SOURCES
    error.cc
    exit_code.cc
    grip.cc
    hash.cc
    image.cc
    image_evidence.cc
    json_strict.cc
    output_files.cc
    pose.cc
    profile_label.cc
    provenance.cc
    rng.cc
  PUBLIC_DEPS
    Eigen3::Eigen
    nlohmann_json::nlohmann_json
    tl::expected
  PRIVATE_DEPS
    opencv_core opencv_imgproc opencv_imgcodecs
    PNG::PNG
    OpenSSL::Crypto
)
target_compile_definitions(rb_common PRIVATE
  RB_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RB_BUILD_TYPE="${CMAKE_BUILD_TYPE}")
