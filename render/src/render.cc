#include "graspflow/render/render.h"

#include <GL/osmesa.h>
#include <dlfcn.h>
#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <mutex>
#include <numbers>
#include <sstream>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/sim/world.h"

// stb's implementation is compiled here only; its own warnings are not ours.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#pragma GCC diagnostic ignored "-Wduplicated-branches"
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

namespace graspflow::render {

bool CameraModel::project(const Vec3& p_O, double& u, double& v) const {
  const Vec3 p_C = X_OC.inverse() * p_O;
  if (p_C.z() <= 0) return false;
  u = cx + fx * p_C.x() / p_C.z();
  v = cy + fy * p_C.y() / p_C.z();
  return true;
}

Vec3 CameraModel::back_project(double u, double v, double z_m) const {
  return X_OC * Vec3((u - cx) / fx * z_m, (v - cy) / fy * z_m, z_m);
}

double depth_buffer_to_metres(double d, double near_m, double far_m) {
  return near_m / (1.0 - d * (1.0 - near_m / far_m));
}

std::string render_scene_mjcf(const objects::ObjectModel& object, const RenderSceneOptions& o) {
  std::ostringstream xml;
  const Rgba& bg = o.background;
  const Rgba& c = o.object_color;
  xml << "<mujoco model=\"graspflow_render\">\n"
      << fmt::format("  <visual>\n    <global offwidth=\"{}\" offheight=\"{}\" fovy=\"45\"/>\n",
                     o.max_width, o.max_height)
      << "    <map znear=\"0.01\" zfar=\"50\"/>\n"
      << "    <headlight ambient=\"0.35 0.35 0.35\" diffuse=\"0.55 0.55 0.55\" "
         "specular=\"0.1 0.1 0.1\"/>\n  </visual>\n"
      << "  <asset>\n"
      << fmt::format(
             "    <texture name=\"background\" type=\"skybox\" builtin=\"flat\" rgb1=\"{0} {1} "
             "{2}\" "
             "rgb2=\"{0} {1} {2}\" width=\"16\" height=\"16\"/>\n",
             bg.r, bg.g, bg.b);
  for (std::size_t p = 0; p < object.parts.size(); ++p) {
    xml << fmt::format("    <mesh name=\"part_{}\" vertex=\"", p);
    const objects::TriangleMesh& mesh = object.parts[p].hull;
    for (const Vec3& v : mesh.vertices)
      xml << fmt::format("{:.9g} {:.9g} {:.9g} ", v.x(), v.y(), v.z());
    if (o.part_faces) {
      xml << "\" face=\"";
      for (const auto& t : mesh.triangles) xml << fmt::format("{} {} {} ", t[0], t[1], t[2]);
    }
    xml << "\"/>\n";
  }
  xml << "  </asset>\n  <worldbody>\n"
      << "    <light directional=\"true\" pos=\"0 0 1\" dir=\"-0.3 0.2 -1\" diffuse=\"0.35 0.35 "
         "0.35\" castshadow=\"false\"/>\n";
  if (o.movable_object) xml << "    <body name=\"object\" mocap=\"true\">\n";
  for (std::size_t p = 0; p < object.parts.size(); ++p) {
    const Rgba& pc = o.part_colors.empty() ? c : o.part_colors[p % o.part_colors.size()];
    xml << fmt::format(
        "    <geom name=\"part_{0}\" type=\"mesh\" mesh=\"part_{0}\" group=\"0\" "
        "rgba=\"{1} {2} {3} {4}\"/>\n",
        p, pc.r, pc.g, pc.b, pc.a);
  }
  if (o.movable_object) xml << "    </body>\n";
  xml << "  </worldbody>\n</mujoco>\n";
  return xml.str();
}

const std::vector<HandBox>& open_hand_boxes() {
  static const std::vector<HandBox> boxes = [] {
    objects::ObjectModel far_box = objects::make_box_object("far_box", Vec3(0.01, 0.01, 0.01));
    for (auto& part : far_box.parts)
      for (Vec3& v : part.hull.vertices) v += Vec3(10, 10, 10);
    far_box.update_mass();
    const sim::World world(far_box, sim::WorldConfig{});
    sim::WorldData data(world);
    data.reset(Pose::Identity(), 0.04);
    const mjModel* m = world.model();
    const mjData* d = data.data();
    std::vector<HandBox> out;
    for (int g = 0; g < m->ngeom; ++g) {
      const int body = m->geom_bodyid[g];
      if (body == world.object_body || body == 0 || m->geom_type[g] != mjGEOM_BOX) continue;
      HandBox box;
      box.X_GB.translation() = Eigen::Map<const Eigen::Vector3d>(d->geom_xpos + 3 * g);
      box.X_GB.linear() =
          Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(d->geom_xmat + 9 * g);
      box.half_size_m = Eigen::Map<const Eigen::Vector3d>(m->geom_size + 3 * g);
      for (int f = 0; f < 2; ++f) {
        const int joint = m->dof_jntid[world.finger_dof[f]];
        if (m->jnt_bodyid[joint] != body) continue;
        box.finger = f;
        box.slide_axis_G = Eigen::Map<const Eigen::Vector3d>(d->xaxis + 3 * joint);
      }
      out.push_back(box);
    }
    if (out.empty()) fail("open_hand_boxes", "panda_hand.xml has no box geoms");
    return out;
  }();
  return boxes;
}

namespace {

// libOSMesa is opened at the first renderer, not linked: with the LLVM it loads it takes ~0.1 s
// of relocation at every program start, and most graspflow commands never render.
struct OsMesa {
  decltype(&OSMesaCreateContextExt) create_context_ext = nullptr;
  decltype(&OSMesaMakeCurrent) make_current = nullptr;
  decltype(&OSMesaDestroyContext) destroy_context = nullptr;
};

const OsMesa& osmesa() {
  static const OsMesa api = [] {
    // RTLD_GLOBAL: its symbols are global, as when linked; MuJoCo's GL loader looks up
    // OSMesaGetProcAddress there.
    void* library = dlopen(GRASPFLOW_OSMESA_LIBRARY, RTLD_NOW | RTLD_GLOBAL);
    if (!library)
      fail("OffscreenRenderer", "cannot load OSMesa ({}): {}", GRASPFLOW_OSMESA_LIBRARY, dlerror());
    auto symbol = [&]<class F>(F& function, const char* name) {
      function = reinterpret_cast<F>(dlsym(library, name));
      if (!function) fail("OffscreenRenderer", "{} has no {}", GRASPFLOW_OSMESA_LIBRARY, name);
    };
    OsMesa out;
    symbol(out.create_context_ext, "OSMesaCreateContextExt");
    symbol(out.make_current, "OSMesaMakeCurrent");
    symbol(out.destroy_context, "OSMesaDestroyContext");
    return out;
  }();
  return api;
}

}  // namespace

struct OffscreenRenderer::State {
  OSMesaContext gl = nullptr;
  std::vector<unsigned char> window;  // OSMesa's default framebuffer (MuJoCo draws to its FBO)
  mjModel* model = nullptr;
  mjData* data = nullptr;
  mjvScene scene;
  mjvOption option;
  mjrContext context;
  bool scene_made = false, context_made = false;

  void make_current() {
    if (!osmesa().make_current(gl, window.data(), GL_UNSIGNED_BYTE, 16, 16))
      fail("OffscreenRenderer", "OSMesaMakeCurrent failed");
  }
  ~State() {
    if (gl) {
      osmesa().make_current(gl, window.data(), GL_UNSIGNED_BYTE, 16, 16);
      if (context_made) mjr_freeContext(&context);
      osmesa().destroy_context(gl);
    }
    if (scene_made) mjv_freeScene(&scene);
    if (data) mj_deleteData(data);
    if (model) mj_deleteModel(model);
  }
};

OffscreenRenderer::OffscreenRenderer(const objects::ObjectModel& object,
                                     const RenderSceneOptions& options)
    : state_(std::make_unique<State>()), options_(options), owner_(std::this_thread::get_id()) {
  if (options.max_width <= 0 || options.max_height <= 0)
    fail("OffscreenRenderer", "image size {}x{} must be positive", options.max_width,
         options.max_height);
  if (object.parts.empty()) fail("OffscreenRenderer", "object '{}' has no parts", object.name);
  open_hand_boxes();  // compiles a sim::World once; before our own compile to keep locks simple
  const std::string xml = render_scene_mjcf(object, options);
  {
    std::lock_guard lock(sim::mujoco_compile_mutex());
    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    const char* name = "graspflow_render.xml";
    if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
      fail("OffscreenRenderer", "cannot allocate MuJoCo's virtual file");
    std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), name)], xml.data(), xml.size());
    char error[1024] = "";
    state_->model = mj_loadXML(name, vfs.get(), error, sizeof(error));
    mj_deleteVFS(vfs.get());
    if (!state_->model)
      fail("OffscreenRenderer", "MuJoCo rejected the render scene of '{}': {}", object.name, error);
  }
  State& s = *state_;
  s.data = mj_makeData(s.model);
  mj_forward(s.model, s.data);
  s.gl = osmesa().create_context_ext(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!s.gl) fail("OffscreenRenderer", "OSMesaCreateContextExt failed (is libOSMesa usable?)");
  s.window.assign(16 * 16 * 4, 0);
  s.make_current();
  mjv_defaultScene(&s.scene);
  mjv_defaultOption(&s.option);
  mjr_defaultContext(&s.context);
  mjv_makeScene(s.model, &s.scene, s.model->ngeom + options.max_overlay_geoms);
  s.scene_made = true;
  mjr_makeContext(s.model, &s.context, mjFONTSCALE_100);
  s.context_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &s.context);
  if (s.context.offWidth < options.max_width || s.context.offHeight < options.max_height)
    fail("OffscreenRenderer", "offscreen buffer is {}x{}, asked for {}x{}", s.context.offWidth,
         s.context.offHeight, options.max_width, options.max_height);
  s.scene.flags[mjRND_SHADOW] = 0;
  s.scene.flags[mjRND_REFLECTION] = 0;
}

OffscreenRenderer::~OffscreenRenderer() = default;

void OffscreenRenderer::render_view(const CameraSpec& spec, bool skybox, bool draw_object,
                                    std::span<const HandOverlay> hands,
                                    std::span<const PointOverlay> points, double point_radius_m,
                                    std::vector<std::uint8_t>* rgb, std::vector<float>* depth,
                                    CameraModel* camera, const std::string& caption) {
  if (std::this_thread::get_id() != owner_)
    fail("OffscreenRenderer", "used on another thread than the one that created its GL context");
  if (spec.width <= 0 || spec.height <= 0)
    fail("camera", "image size {}x{} must be positive", spec.width, spec.height);
  if (spec.width > options_.max_width || spec.height > options_.max_height)
    fail("camera", "image size {}x{} exceeds the renderer's {}x{}", spec.width, spec.height,
         options_.max_width, options_.max_height);
  if (!(spec.distance_m > 0) || !std::isfinite(spec.distance_m))
    fail("camera", "distance_m must be positive (got {})", spec.distance_m);
  if (!(spec.fovy_deg > 0 && spec.fovy_deg < 180))
    fail("camera", "fovy_deg must be in (0, 180) (got {})", spec.fovy_deg);
  const std::size_t overlay = hands.size() * open_hand_boxes().size() + points.size();
  if (overlay > static_cast<std::size_t>(options_.max_overlay_geoms))
    fail("render", "{} overlay geoms exceed the renderer's {}", overlay,
         options_.max_overlay_geoms);
  State& s = *state_;
  s.make_current();
  s.model->vis.global.fovy = static_cast<float>(spec.fovy_deg);
  mjvCamera cam;
  mjv_defaultCamera(&cam);
  cam.type = mjCAMERA_FREE;
  for (int i = 0; i < 3; ++i) cam.lookat[i] = spec.lookat[i];
  cam.distance = spec.distance_m;
  cam.azimuth = spec.azimuth_deg;
  cam.elevation = spec.elevation_deg;
  s.option.geomgroup[0] = draw_object ? 1 : 0;
  s.scene.flags[mjRND_SKYBOX] = skybox ? 1 : 0;
  mjv_updateScene(s.model, s.data, &s.option, nullptr, &cam, mjCAT_ALL, &s.scene);

  auto add_geom = [&](int type, const Vec3& half_size, const Pose& X, const Rgba& c) {
    mjvGeom* g = &s.scene.geoms[s.scene.ngeom++];
    const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor> R = X.linear();
    const float rgba[4] = {c.r, c.g, c.b, c.a};
    mjv_initGeom(g, type, half_size.data(), X.translation().data(), R.data(), rgba);
    g->category = mjCAT_DECOR;
    g->specular = 0.1f;
  };
  for (const HandOverlay& hand : hands)
    for (const HandBox& box : open_hand_boxes()) {
      // The boxes were read fully open (0.04 m per finger): slide the fingers in.
      Pose X_GB = box.X_GB;
      if (box.finger >= 0)
        X_GB.translation() += (hand.finger_opening_m[static_cast<std::size_t>(box.finger)] -
                               grasp_frame::kMaxFingerOpening) *
                              box.slide_axis_G;
      add_geom(mjGEOM_BOX, box.half_size_m, hand.X_OG * X_GB, hand.color);
    }
  for (const PointOverlay& point : points) {
    Pose X = Pose::Identity();
    X.translation() = point.p_O;
    add_geom(mjGEOM_SPHERE, Vec3::Constant(point_radius_m), X, point.color);
  }

  const mjvGLCamera gl = mjv_averageCamera(&s.scene.camera[0], &s.scene.camera[1]);
  const mjrRect viewport{0, 0, spec.width, spec.height};
  mjr_render(viewport, &s.scene, &s.context);
  if (!caption.empty())
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, caption.c_str(), "", &s.context);

  // Camera model of what mjr_render drew: the frustum at the near plane, with the horizontal
  // extent set from the aspect ratio about frustum_center.
  CameraModel model;
  const Vec3 pos(gl.pos[0], gl.pos[1], gl.pos[2]);
  const Vec3 forward = Vec3(gl.forward[0], gl.forward[1], gl.forward[2]).normalized();
  Vec3 up(gl.up[0], gl.up[1], gl.up[2]);
  up = (up - up.dot(forward) * forward).normalized();
  model.X_OC.translation() = pos;
  model.X_OC.linear().col(0) = forward.cross(up);
  model.X_OC.linear().col(1) = -up;
  model.X_OC.linear().col(2) = forward;
  const double near = gl.frustum_near, far = gl.frustum_far;
  const double height = gl.frustum_top - gl.frustum_bottom;  // at the near plane
  const double half_width = 0.5 * height * spec.width / spec.height;
  model.width = spec.width;
  model.height = spec.height;
  model.fy = spec.height * near / height;
  model.fx = spec.width * near / (2 * half_width);
  model.cy = spec.height * gl.frustum_top / height;
  model.cx = spec.width * (half_width - gl.frustum_center) / (2 * half_width);
  model.near_m = near;
  model.far_m = far;
  if (camera) *camera = model;

  const std::size_t n = std::size_t(spec.width) * spec.height;
  std::vector<std::uint8_t> raw_rgb(rgb ? 3 * n : 0);
  std::vector<float> raw_depth(depth ? n : 0);
  mjr_readPixels(rgb ? raw_rgb.data() : nullptr, depth ? raw_depth.data() : nullptr, viewport,
                 &s.context);
  // OpenGL's rows run from the bottom.
  if (rgb) {
    rgb->resize(3 * n);
    const std::size_t row = 3 * std::size_t(spec.width);
    for (int v = 0; v < spec.height; ++v)
      std::memcpy(rgb->data() + row * v, raw_rgb.data() + row * (spec.height - 1 - v), row);
  }
  if (depth) {
    depth->resize(n);
    for (int v = 0; v < spec.height; ++v)
      for (int u = 0; u < spec.width; ++u) {
        const float d = raw_depth[std::size_t(spec.height - 1 - v) * spec.width + u];
        (*depth)[std::size_t(v) * spec.width + u] =
            d < 1.0f ? static_cast<float>(depth_buffer_to_metres(d, near, far)) : 0.0f;
      }
  }
}

CameraModel OffscreenRenderer::camera_model(const CameraSpec& spec) {
  // Rendering a 1x1 view is the simplest way to get exactly the camera mjr_render uses.
  CameraSpec tiny = spec;
  CameraModel model;
  render_view(tiny, false, false, {}, {}, 0, nullptr, nullptr, &model);
  return model;
}

Image OffscreenRenderer::render(const CameraSpec& spec, std::span<const HandOverlay> hands,
                                std::span<const PointOverlay> points, double point_radius_m,
                                bool draw_object) {
  Image image;
  render_view(spec, true, draw_object, hands, points, point_radius_m, &image.rgb, nullptr, nullptr);
  image.width = spec.width;
  image.height = spec.height;
  return image;
}

Image OffscreenRenderer::render(const CameraSpec& spec, std::span<const HandOverlay> hands,
                                const std::string& caption) {
  Image image;
  render_view(spec, true, true, hands, {}, 0, &image.rgb, nullptr, nullptr, caption);
  image.width = spec.width;
  image.height = spec.height;
  return image;
}

void OffscreenRenderer::set_object_pose(const Pose& X_WO) {
  if (!options_.movable_object)
    fail("OffscreenRenderer::set_object_pose", "the scene was made without movable_object");
  State& s = *state_;
  const Eigen::Quaterniond q(X_WO.linear());
  for (int i = 0; i < 3; ++i) s.data->mocap_pos[i] = X_WO.translation()[i];
  s.data->mocap_quat[0] = q.w();
  s.data->mocap_quat[1] = q.x();
  s.data->mocap_quat[2] = q.y();
  s.data->mocap_quat[3] = q.z();
  mj_kinematics(s.model, s.data);
}

DepthImage OffscreenRenderer::render_depth(const CameraSpec& spec) {
  DepthImage out;
  render_view(spec, false, true, {}, {}, 0, nullptr, &out.depth_m, &out.camera);
  return out;
}

Image tile_images(std::span<const Image> images, int columns) {
  if (images.empty() || columns <= 0) fail("tile_images", "no images or no columns");
  const int w = images[0].width, h = images[0].height;
  const int rows = (static_cast<int>(images.size()) + columns - 1) / columns;
  Image out;
  out.width = w * columns;
  out.height = h * rows;
  out.rgb.assign(std::size_t(out.width) * out.height * 3, 255);
  for (std::size_t i = 0; i < images.size(); ++i) {
    if (images[i].width != w || images[i].height != h) fail("tile_images", "images differ in size");
    const int x0 = static_cast<int>(i % columns) * w, y0 = static_cast<int>(i / columns) * h;
    for (int v = 0; v < h; ++v)
      std::memcpy(&out.rgb[3 * (std::size_t(y0 + v) * out.width + x0)], images[i].pixel(0, v),
                  3 * std::size_t(w));
  }
  return out;
}

namespace {
void append_bytes(void* context, void* data, int size) {
  auto* out = static_cast<std::string*>(context);
  out->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
}
}  // namespace

void write_png(const std::filesystem::path& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != std::size_t(image.width) * image.height * 3)
    fail(path.string(), "image is empty or inconsistent ({}x{})", image.width, image.height);
  std::string bytes;
  if (!stbi_write_png_to_func(append_bytes, &bytes, image.width, image.height, 3, image.rgb.data(),
                              image.width * 3))
    fail(path.string(), "PNG encoding failed");
  write_file_atomically(path, bytes);
}

Image read_png(const std::filesystem::path& path) {
  int w = 0, h = 0, channels = 0;
  unsigned char* data = stbi_load(path.c_str(), &w, &h, &channels, 3);
  if (!data) fail(path.string(), "cannot read PNG: {}", stbi_failure_reason());
  Image image;
  image.width = w;
  image.height = h;
  image.rgb.assign(data, data + std::size_t(w) * h * 3);
  stbi_image_free(data);
  return image;
}

}  // namespace graspflow::render
