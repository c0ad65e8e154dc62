#include "replanbench/render/renderer.h"

#include <GL/osmesa.h>

#include <algorithm>
#include <cstring>
#include <optional>
#include <string>

#include "replanbench/common/check.h"
#include "replanbench/common/enum_names.h"
#include "replanbench/common/error.h"
#include "replanbench/sim/mujoco_guard.h"

namespace replanbench::render {

namespace {

constexpr int kMaxGeoms = 2000;

}  // namespace

constexpr auto kQualityNames =
    std::to_array<EnumName<Quality>>({{Quality::kFast, "fast"}, {Quality::kHigh, "high"}});
static_assert(CoversEnum(kQualityNames));

Quality ParseQuality(std::string_view text, std::string_view what) {
  if (const std::optional<Quality> q = ParseName(kQualityNames, text)) return *q;
  throw InputError(std::string(what) + ": expected " + ExpectedNames(kQualityNames) + ", found '" +
                   std::string(text) + "'");
}

const char* QualityName(Quality q) { return NameOf(kQualityNames, q); }

long Segmentation::Count(int body_id) const {
  return static_cast<long>(std::count(body.begin(), body.end(), body_id));
}

Image Segmentation::ToColorImage() const {
  Image img(width, height, 3);
  for (std::size_t i = 0; i < body.size(); ++i) {
    const int id = body[i];
    std::uint8_t* px = &img.pixels[3 * i];
    if (id < 0) {
      px[0] = px[1] = px[2] = 0;
      continue;
    }
    // a fixed, well-spread colour per id (multiplicative hashing)
    const std::uint32_t h = static_cast<std::uint32_t>(id + 1) * 2654435761u;
    px[0] = static_cast<std::uint8_t>(64 + (h >> 24) % 192);
    px[1] = static_cast<std::uint8_t>(64 + (h >> 16) % 192);
    px[2] = static_cast<std::uint8_t>(64 + (h >> 8) % 192);
  }
  return img;
}

// The OSMesa context and the colour buffer it draws into (MuJoCo itself draws into its own
// off-screen framebuffer object inside this context).
struct Renderer::GlContext {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> buffer;
  int width = 0, height = 0;

  GlContext(int w, int h) : buffer(std::size_t(w) * h * 4), width(w), height(h) {
    context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
    if (!context) throw SimError("render: OSMesaCreateContextExt failed");
    MakeCurrent();
  }
  ~GlContext() {
    if (context) OSMesaDestroyContext(context);
  }
  void MakeCurrent() {
    if (!OSMesaMakeCurrent(context, buffer.data(), GL_UNSIGNED_BYTE, width, height)) {
      throw SimError("render: OSMesaMakeCurrent failed");
    }
  }
};

// One mjrContext (fonts, textures, off-screen framebuffers), made from a copy of the model's
// visual settings with the renderer's size and sample count.
struct Renderer::MjContext {
  mjrContext context;

  MjContext(const mjModel* model, int width, int height, int samples, int shadow_size) {
    mjr_defaultContext(&context);
    // a shallow copy of the model struct: only its visual settings differ, the arrays are
    // shared and read-only
    mjModel settings = *model;
    settings.vis.global.offwidth = width;
    settings.vis.global.offheight = height;
    settings.vis.quality.offsamples = samples;
    settings.vis.quality.shadowsize = shadow_size;
    mjrContext* c = &context;
    sim::GuardedCallOrThrow("render: mjr_makeContext", [&] {
      mjr_makeContext(&settings, c, mjFONTSCALE_100);
      mjr_setBuffer(mjFB_OFFSCREEN, c);
    });
    if (context.currentBuffer != mjFB_OFFSCREEN) {
      mjr_freeContext(&context);
      throw SimError("render: the off-screen framebuffer is not supported by this GL");
    }
  }
  ~MjContext() { mjr_freeContext(&context); }
};

void Renderer::SceneDeleter::operator()(mjvScene* scene) const {
  mjv_freeScene(scene);
  delete scene;
}

Renderer::Renderer(const sim::World& world, RenderOptions options)
    : world_(world), options_(options) {
  if (options_.max_width <= 0 || options_.max_height <= 0) {
    throw InputError("render: frame size must be positive, found " +
                     std::to_string(options_.max_width) + "x" +
                     std::to_string(options_.max_height));
  }
  sim::InstallMujocoHooks();
  gl_ = std::make_unique<GlContext>(options_.max_width, options_.max_height);
  scene_.reset(new mjvScene);
  mjvScene* scn = scene_.get();
  const mjModel* m = world_.model();
  mjv_defaultScene(scn);
  sim::GuardedCallOrThrow("render: mjv_makeScene", [&] { mjv_makeScene(m, scn, kMaxGeoms); });
  mjv_defaultOption(&option_);
  mjv_defaultCamera(&camera_);
  const bool high = options_.quality == Quality::kHigh;
  main_ = std::make_unique<MjContext>(m, options_.max_width, options_.max_height, high ? 4 : 0,
                                      high ? m->vis.quality.shadowsize : 0);
}

Renderer::~Renderer() {
  // the MuJoCo contexts are freed while this renderer's GL context is current
  if (gl_)
    OSMesaMakeCurrent(gl_->context, gl_->buffer.data(), GL_UNSIGNED_BYTE, gl_->width, gl_->height);
  plain_.reset();
  main_.reset();
}

Renderer::MjContext& Renderer::PlainContext() {
  if (options_.quality == Quality::kFast) return *main_;
  if (!plain_) {
    plain_ =
        std::make_unique<MjContext>(world_.model(), options_.max_width, options_.max_height, 0, 0);
  }
  return *plain_;
}

void Renderer::Prepare(const mjData* data, std::string_view camera, int width, int height,
                       Pass pass, int only_body) {
  if (width <= 0 || height <= 0 || width > options_.max_width || height > options_.max_height) {
    throw InputError("render: requested " + std::to_string(width) + "x" + std::to_string(height) +
                     ", expected a size within the renderer's " +
                     std::to_string(options_.max_width) + "x" +
                     std::to_string(options_.max_height));
  }
  camera_.type = mjCAMERA_FIXED;
  camera_.fixedcamid = world_.CameraId(camera);
  gl_->MakeCurrent();
  const mjModel* m = world_.model();
  mjvScene* scn = scene_.get();
  mjvOption* opt = &option_;
  mjvCamera* cam = &camera_;
  // mjv_updateScene reads the data; its signature is not const-correct
  mjData* d = const_cast<mjData*>(data);
  sim::GuardedCallOrThrow("render: mjv_updateScene",
                          [&] { mjv_updateScene(m, d, opt, nullptr, cam, mjCAT_ALL, scn); });
  // before the one-body filter, which drops the extra geoms with every other body's
  ApplySceneEdits(m, data, camera_.fixedcamid, edits_, scn);
  const bool segment = pass == Pass::kSegment;
  scn->flags[mjRND_SEGMENT] = segment;
  scn->flags[mjRND_IDCOLOR] = segment;
  scn->flags[mjRND_SHADOW] = !segment && options_.quality == Quality::kHigh;
  scn->flags[mjRND_SKYBOX] = !segment;
  scn->flags[mjRND_REFLECTION] = 0;
  if (only_body >= 0) {
    // keep only the geoms of one body (segids are reassigned by mjr_render from positions)
    int n = 0;
    for (int i = 0; i < scn->ngeom; ++i) {
      const mjvGeom& g = scn->geoms[i];
      if (g.objtype == mjOBJ_GEOM && m->geom_bodyid[g.objid] == only_body) {
        scn->geoms[n] = g;
        scn->geoms[n].segid = n;
        ++n;
      }
    }
    scn->ngeom = n;
  }
  if (light_scale_ != 1.0) {
    const float s = static_cast<float>(light_scale_);
    for (int i = 0; i < scn->nlight; ++i) {
      for (int k = 0; k < 3; ++k) {
        scn->lights[i].ambient[k] *= s;
        scn->lights[i].diffuse[k] *= s;
        scn->lights[i].specular[k] *= s;
      }
    }
  }
}

void Renderer::Draw(MjContext& context, int width, int height, bool read_depth) {
  const mjrRect viewport = {0, 0, width, height};
  mjvScene* scn = scene_.get();
  mjrContext* con = &context.context;
  const std::size_t n = std::size_t(width) * height;
  rgb_buffer_.resize(3 * n);
  if (read_depth) depth_buffer_.resize(n);
  unsigned char* rgb = rgb_buffer_.data();
  // depth only where it is used: with multisampling, reading it costs a second resolve blit
  float* depth = read_depth ? depth_buffer_.data() : nullptr;
  sim::GuardedCallOrThrow("render: mjr_render", [&] {
    mjr_setBuffer(mjFB_OFFSCREEN, con);
    mjr_render(viewport, scn, con);
    mjr_readPixels(rgb, depth, viewport, con);
  });
}

Image Renderer::Rgb(const mjData* data, std::string_view camera, int width, int height) {
  Prepare(data, camera, width, height, Pass::kColor, -1);
  Draw(*main_, width, height);
  Image img(width, height, 3);
  const std::size_t row = std::size_t(width) * 3;
  for (int y = 0; y < height; ++y) {
    // OpenGL rows run bottom-up
    std::memcpy(&img.pixels[y * row], &rgb_buffer_[(height - 1 - y) * row], row);
  }
  return img;
}

std::vector<float> Renderer::Depth(const mjData* data, std::string_view camera, int width,
                                   int height) {
  Prepare(data, camera, width, height, Pass::kColor, -1);
  Draw(PlainContext(), width, height, /*read_depth=*/true);
  const mjModel* m = world_.model();
  const double extent = m->stat.extent;
  const double znear = m->vis.map.znear * extent, zfar = m->vis.map.zfar * extent;
  std::vector<float> out(std::size_t(width) * height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      // window depth in [0, 1] of a standard perspective projection to eye distance
      const double d = depth_buffer_[std::size_t(height - 1 - y) * width + x];
      out[std::size_t(y) * width + x] =
          static_cast<float>(znear * zfar / (zfar - d * (zfar - znear)));
    }
  }
  return out;
}

std::vector<int> Renderer::ReadSegment(MjContext& context, int width, int height) {
  Draw(context, width, height);
  const mjModel* m = world_.model();
  const mjvScene* scn = scene_.get();
  // segid -> body id of the geom that carries it
  std::vector<int> body_of_segid;
  for (int i = 0; i < scn->ngeom; ++i) {
    const mjvGeom& g = scn->geoms[i];
    if (g.segid < 0) continue;
    if (g.segid >= static_cast<int>(body_of_segid.size())) body_of_segid.resize(g.segid + 1, -1);
    if (g.objtype == mjOBJ_GEOM && g.objid >= 0) body_of_segid[g.segid] = m->geom_bodyid[g.objid];
  }
  std::vector<int> out(std::size_t(width) * height, -1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const unsigned char* px = &rgb_buffer_[3 * (std::size_t(height - 1 - y) * width + x)];
      // mjRND_IDCOLOR paints geom segid + 1 as r + 256 g + 65536 b; 0 is the background
      const int segid = px[0] + 256 * px[1] + 65536 * px[2] - 1;
      if (segid < 0 || segid >= static_cast<int>(body_of_segid.size())) continue;
      out[std::size_t(y) * width + x] = body_of_segid[segid];
    }
  }
  return out;
}

Segmentation Renderer::Segment(const mjData* data, std::string_view camera, int width, int height) {
  Prepare(data, camera, width, height, Pass::kSegment, -1);
  Segmentation seg;
  seg.width = width;
  seg.height = height;
  seg.body = ReadSegment(PlainContext(), width, height);
  return seg;
}

long Renderer::VisiblePixels(const mjData* data, std::string_view camera, std::string_view body,
                             int width, int height) {
  const int id = world_.BodyId(body);
  Prepare(data, camera, width, height, Pass::kSegment, -1);
  const std::vector<int> full = ReadSegment(PlainContext(), width, height);
  return std::count(full.begin(), full.end(), id);
}

long Renderer::CoveredPixels(const mjData* data, std::string_view camera, std::string_view body,
                             int width, int height) {
  const int id = world_.BodyId(body);
  Prepare(data, camera, width, height, Pass::kSegment, id);
  const std::vector<int> alone = ReadSegment(PlainContext(), width, height);
  return std::count(alone.begin(), alone.end(), id);
}

Segmentation Renderer::SegmentAlone(const mjData* data, std::string_view camera,
                                    std::string_view body, int width, int height) {
  const int id = world_.BodyId(body);
  Prepare(data, camera, width, height, Pass::kSegment, id);
  Segmentation seg;
  seg.width = width;
  seg.height = height;
  seg.body = ReadSegment(PlainContext(), width, height);
  return seg;
}

double Renderer::VisibleFraction(const mjData* data, std::string_view camera, std::string_view body,
                                 int width, int height) {
  const long covered = CoveredPixels(data, camera, body, width, height);
  if (covered == 0) return 0.0;
  const long visible = VisiblePixels(data, camera, body, width, height);
  return std::min(1.0, static_cast<double>(visible) / static_cast<double>(covered));
}

}  // namespace replanbench::render
