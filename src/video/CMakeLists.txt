# Videos of the skills: WebM (VP8) through FFmpeg's libraries, the motion recorder and the replay
# of a stored attempt.
rb_module(video
  SOURCES
    motion.cc
    replay.cc
    webm.cc
  PUBLIC_DEPS
    rb::common
    rb::sim
    rb::store
  PRIVATE_DEPS
    rb::loop
    rb::env
    rb::render
    PkgConfig::FFMPEG
)
