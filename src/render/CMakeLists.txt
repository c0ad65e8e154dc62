# The link line stays free of EGL, GLX and GUI libraries: MuJoCo 2.2.2's GL loader probes
# eglGetProcAddress before OSMesaGetProcAddress, so only libOSMesa may provide GL here.
rb_module(render
  SOURCES
    annotate.cc
    renderer.cc
    scene_edits.cc
  PUBLIC_DEPS
    rb::common
    rb::sim
  PRIVATE_DEPS
    PkgConfig::OSMESA
)
