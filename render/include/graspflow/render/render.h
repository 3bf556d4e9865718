// Off-screen rendering of an object (and of grasps and points drawn over it) with MuJoCo's
// renderer on an OSMesa context: no display, no GPU (REFERENCE.md section 4).
//
// The renderer compiles its own MJCF scene (render_scene_mjcf()): the object's convex parts as
// mesh geoms at the object frame O = world frame, a neutral flat skybox, a headlight and one
// directional light, and <visual><global offwidth offheight/> sized for the largest image asked
// for. The labeling world (world.h) is not touched: rendering never changes labeling physics.
//
// Cameras are MuJoCo free cameras: they look at `lookat` (O, m) from `distance_m`, turned by
// `azimuth_deg` about +z (0 looks along +x) and `elevation_deg` (negative: from above looking
// down, MuJoCo's convention); `fovy_deg` is the vertical field of view; pixels are square.
//
// Threads: an OffscreenRenderer owns one OSMesa GL context and must be used only on the thread
// that created it (checked). Make one per thread for parallel rendering.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "graspflow/core/pose.h"
#include "graspflow/objects/object.h"

namespace graspflow::render {

struct CameraSpec {
  Vec3 lookat = Vec3::Zero();  // m, object frame
  double distance_m = 0.5;
  double azimuth_deg = 45.0;
  double elevation_deg = -30.0;
  double fovy_deg = 45.0;
  int width = 640;  // pixels
  int height = 480;
};

// Pinhole model of a rendered view. X_OC: camera frame C in the object frame, C with x right,
// y down, z forward (the computer-vision convention). Pixel (u, v) has its centre at
// (u + 0.5, v + 0.5), u to the right, v down from the top row.
struct CameraModel {
  Pose X_OC = Pose::Identity();
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  int width = 0, height = 0;
  double near_m = 0, far_m = 0;  // clip planes of the depth buffer
  // Pixel coordinates of a point given in O; false if it is behind the camera.
  bool project(const Vec3& p_O, double& u, double& v) const;
  // The point at metric depth z (along the camera's z) through pixel (u, v), in O.
  Vec3 back_project(double u, double v, double z_m) const;
};

// An 8-bit RGB image, rows from the top.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3
  const std::uint8_t* pixel(int u, int v) const { return &rgb[3 * (std::size_t(v) * width + u)]; }
};

// Metric depth, rows from the top; 0 where nothing was hit.
struct DepthImage {
  CameraModel camera;
  std::vector<float> depth_m;  // width * height
};

// Converts an OpenGL depth-buffer value d in [0, 1] to metric depth along the camera axis:
// near / (1 - d (1 - near / far)) (the inverse of the standard perspective depth mapping).
double depth_buffer_to_metres(double d, double near_m, double far_m);

struct Rgba {
  float r = 1, g = 1, b = 1, a = 1;
};

// Hands drawn at grasp poses: the Panda hand's boxes (palm, finger links, pads) at X_OG, each
// finger at its opening (default fully open).
struct HandOverlay {
  Pose X_OG = Pose::Identity();
  Rgba color{0.2f, 0.8f, 0.2f, 0.35f};
  std::array<double, 2> finger_opening_m{0.04, 0.04};  // per finger, 0..0.04 (0 left, 1 right)
};

// Points drawn as small spheres.
struct PointOverlay {
  Vec3 p_O = Vec3::Zero();
  Rgba color{0.1f, 0.3f, 0.9f, 1.0f};
};

struct RenderSceneOptions {
  int max_width = 640;  // offscreen buffer size: the largest image this renderer can make
  int max_height = 480;
  Rgba object_color{0.85f, 0.35f, 0.2f, 1.0f};
  Rgba background{0.82f, 0.82f, 0.82f, 1.0f};  // neutral grey
  int max_overlay_geoms = 4096;
  // The object's geoms on a mocap body, so set_object_pose() can move them (trial traces).
  bool movable_object = false;
  // Part p's colour is part_colors[p % size] (empty: object_color for every part).
  std::vector<Rgba> part_colors;
  // Draw each part's own triangles instead of their convex hull (MuJoCo's default for a mesh
  // of vertices): a source mesh, concave or open, drawn as it is (object sheets).
  bool part_faces = false;
};

// MJCF text of the render scene for `object`.
std::string render_scene_mjcf(const objects::ObjectModel& object,
                              const RenderSceneOptions& options);

// One hand box in the grasp frame G (open hand, fingers at 0.04 m): centre, rotation, half sizes.
struct HandBox {
  Pose X_GB = Pose::Identity();
  Vec3 half_size_m = Vec3::Zero();
  int finger = -1;                   // the finger it moves with (0 left, 1 right), -1 the palm
  Vec3 slide_axis_G = Vec3::Zero();  // the finger joint's opening direction
};
// The boxes of the simulated hand (assets/panda_hand.xml), fully open, read from a compiled
// World so the picture matches what is simulated.
const std::vector<HandBox>& open_hand_boxes();

class OffscreenRenderer {
 public:
  OffscreenRenderer(const objects::ObjectModel& object, const RenderSceneOptions& options = {});
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  // The camera model of a view (no rendering).
  CameraModel camera_model(const CameraSpec& spec);
  Image render(const CameraSpec& spec, std::span<const HandOverlay> hands = {},
               std::span<const PointOverlay> points = {}, double point_radius_m = 0.002,
               bool draw_object = true);
  // With `caption`: that text (lines split at '\n') drawn at the top left.
  Image render(const CameraSpec& spec, std::span<const HandOverlay> hands,
               const std::string& caption);
  // Depth of the object alone (no overlays, no skybox).
  DepthImage render_depth(const CameraSpec& spec);
  // Moves the object (RenderSceneOptions::movable_object only): its frame O at X_WO in the
  // scene's frame, which is O otherwise.
  void set_object_pose(const Pose& X_WO);

  struct State;  // MuJoCo model, scene and GL context, defined in render.cc

 private:
  void render_view(const CameraSpec& spec, bool skybox, bool draw_object,
                   std::span<const HandOverlay> hands, std::span<const PointOverlay> points,
                   double point_radius_m, std::vector<std::uint8_t>* rgb, std::vector<float>* depth,
                   CameraModel* camera, const std::string& caption = {});
  std::unique_ptr<State> state_;
  RenderSceneOptions options_;
  std::thread::id owner_;
};

// Tiles images of equal size into `columns` columns.
Image tile_images(std::span<const Image> images, int columns);

// PNG through stb_image_write, written atomically (AtomicOutput); read back through stb_image.
void write_png(const std::filesystem::path& path, const Image& image);
Image read_png(const std::filesystem::path& path);

}  // namespace graspflow::render
