// graspflow render: a PNG snapshot of an object, with hands at grasp poses (coloured by label or
// score, translucent) and/or an observation's points, from one camera or a grid of views.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <numeric>

#include "commands.h"
#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/render/observation.h"
#include "graspflow/render/render.h"

namespace graspflow::cli {
namespace {

struct RenderOptions {
  ObjectSource objects;
  std::string object_name, grasps_file, color_by = "auto", order = "best", cloud_file, out_file;
  int top = 10;
  double distance = 0, azimuth = 45, elevation = -30, fovy = 45;
  int width = 640, height = 480;
  bool grid = false, hide_object = false;
};

// Score colour map: red (worst shown) through yellow to green (best shown).
render::Rgba score_color(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return {static_cast<float>(t < 0.5 ? 0.9 : 0.9 * (1 - t) * 2),
          static_cast<float>(t < 0.5 ? 0.9 * t * 2 : 0.8), 0.1f, 0.35f};
}

std::vector<render::HandOverlay> load_hands(const RenderOptions& o) {
  std::vector<render::HandOverlay> hands;
  if (o.grasps_file.empty()) return hands;
  const std::vector<Pose> poses = objects::read_grasp_poses(o.grasps_file);
  std::vector<double> scores;
  std::vector<std::int8_t> labels;
  {
    const h5::File file = h5::File::open_read(o.grasps_file);
    const h5::Location root = file.root();
    if (h5::exists(root, "scores")) scores = h5::read<double>(root, "scores");
    if (h5::exists(root, "label")) labels = h5::read<std::int8_t>(root, "label");
  }
  std::string by = o.color_by;
  if (by == "auto") by = !labels.empty() ? "label" : !scores.empty() ? "score" : "none";
  if (by == "label" && labels.size() != poses.size())
    fail(o.grasps_file, "--color-by label needs a 'label' dataset (a shard or a labeled file)");
  if (by == "score" && scores.size() != poses.size())
    fail(o.grasps_file, "--color-by score needs a 'scores' dataset (a sampled grasp file)");
  // The best first: by score when there are scores, else held before dropped, else file order.
  std::vector<std::size_t> order(poses.size());
  std::iota(order.begin(), order.end(), 0);
  if (o.order == "best" && scores.size() == poses.size()) {
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return scores[a] > scores[b]; });
  } else if (o.order == "best" && labels.size() == poses.size()) {
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return labels[a] > labels[b]; });
  }
  order.resize(std::min<std::size_t>(order.size(), static_cast<std::size_t>(o.top)));
  double lo = 1e300, hi = -1e300;
  for (std::size_t i : order)
    if (!scores.empty()) lo = std::min(lo, scores[i]), hi = std::max(hi, scores[i]);
  for (std::size_t i : order) {
    render::HandOverlay hand;
    hand.X_OG = poses[i];
    if (by == "label")
      hand.color =
          labels[i] ? render::Rgba{0.1f, 0.8f, 0.1f, 0.35f} : render::Rgba{0.9f, 0.1f, 0.1f, 0.35f};
    else if (by == "score")
      hand.color = score_color(hi > lo ? (scores[i] - lo) / (hi - lo) : 1.0);
    else
      hand.color = {0.3f, 0.55f, 0.95f, 0.35f};
    hands.push_back(hand);
  }
  return hands;
}

void run_render(const RenderOptions& o) {
  if (o.width <= 0 || o.height <= 0)
    fail("--width/--height", "image size {}x{} must be positive", o.width, o.height);
  if (o.top <= 0) fail("--top", "must be positive (got {})", o.top);
  if (o.distance < 0) fail("--distance", "must be positive (got {})", o.distance);
  { AtomicOutput check(o.out_file); }
  const objects::ObjectModel object = load_one_object(o.objects, o.object_name);
  const std::vector<render::HandOverlay> hands = load_hands(o);
  std::vector<render::PointOverlay> points;
  if (!o.cloud_file.empty())
    for (const Vec3& p : render::read_observation(o.cloud_file).points)
      points.push_back({p, render::Rgba{0.1f, 0.35f, 0.9f, 1.0f}});

  const Eigen::AlignedBox3d box = object.bounds();
  render::CameraSpec camera;
  camera.lookat = box.center();
  camera.azimuth_deg = o.azimuth;
  camera.elevation_deg = o.elevation;
  camera.fovy_deg = o.fovy;
  camera.width = o.width;
  camera.height = o.height;
  // Default distance: the object's bounding sphere (grown by a hand length when hands are
  // drawn) fills the view.
  const double radius = 0.5 * box.diagonal().norm() + (hands.empty() ? 0.0 : 0.1);
  camera.distance_m =
      o.distance > 0 ? o.distance : 1.1 * radius / std::sin(0.5 * o.fovy * std::numbers::pi / 180);

  render::RenderSceneOptions scene;
  scene.max_width = o.width;
  scene.max_height = o.height;
  scene.max_overlay_geoms =
      static_cast<int>(hands.size() * render::open_hand_boxes().size() + points.size() + 16);
  if (!points.empty() && o.hide_object == false) scene.object_color.a = 0.35f;
  render::OffscreenRenderer renderer(object, scene);
  const double point_radius = std::max(0.0015, 0.006 * radius);
  render::Image image;
  if (o.grid) {
    std::vector<render::Image> views;
    for (int k = 0; k < 4; ++k) {
      render::CameraSpec view = camera;
      view.azimuth_deg = o.azimuth + 90.0 * k;
      views.push_back(renderer.render(view, hands, points, point_radius, !o.hide_object));
    }
    image = render::tile_images(views, 2);
  } else {
    image = renderer.render(camera, hands, points, point_radius, !o.hide_object);
  }
  render::write_png(o.out_file, image);
  std::printf("rendered %s with %zu hands and %zu points (%dx%d) to %s\n", object.name.c_str(),
              hands.size(), points.size(), image.width, image.height, o.out_file.c_str());
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render a PNG of an object with hands at grasp poses and/or observed points");
  add_object_source_options(*cmd, o->objects);
  cmd->add_option("--object", o->object_name, "Object name in the --objects set");
  cmd->add_option("--grasps", o->grasps_file,
                  "Grasp file, shard or labeled file whose grasps to draw")
      ->check(ExistingFile);
  cmd->add_option("--top", o->top, "Draw the best K grasps (by score, else held first)");
  cmd->add_option("--order", o->order, "Which grasps --top takes: best (score, else held) or file")
      ->check(OneOf({"best", "file"}));
  cmd->add_option("--color-by", o->color_by, "Hand colours: label (green held, red not), score")
      ->check(OneOf({"auto", "label", "score", "none"}));
  cmd->add_option("--cloud", o->cloud_file, "Observation file whose points to draw")
      ->check(ExistingFile);
  cmd->add_flag("--hide-object", o->hide_object, "Draw only the overlays");
  cmd->add_option("--distance", o->distance, "Camera distance, m (default: fit the object)");
  cmd->add_option("--azimuth", o->azimuth, "Camera azimuth, deg");
  cmd->add_option("--elevation", o->elevation, "Camera elevation, deg (negative: from above)");
  cmd->add_option("--fovy", o->fovy, "Vertical field of view, deg");
  cmd->add_option("--width", o->width, "Image width, pixels (of each view)");
  cmd->add_option("--height", o->height, "Image height, pixels (of each view)");
  cmd->add_flag("--grid", o->grid, "Four views 90 deg apart in a 2x2 grid");
  cmd->add_option("--out", o->out_file, "Output PNG")->required();
  cmd->callback([o] { run_guarded("render", [&] { run_render(*o); }); });
}

}  // namespace graspflow::cli
