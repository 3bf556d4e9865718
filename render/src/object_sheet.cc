#include "graspflow/render/object_sheet.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include "graspflow/core/error.h"

namespace graspflow::render {
namespace {

constexpr double kPi = std::numbers::pi;

// One camera for both halves: from the front-left and above, fitted to the bounding sphere of
// the parts and the source, the object pushed down to leave the top for the caption.
CameraSpec sheet_camera(const Eigen::AlignedBox3d& box, const ObjectSheetOptions& o) {
  CameraSpec camera;
  camera.azimuth_deg = 45;
  camera.elevation_deg = -25;
  camera.fovy_deg = o.fovy_deg;
  camera.width = o.frame_width;
  camera.height = o.frame_height;
  const double radius = std::max(0.5 * box.sizes().norm(), 1e-4);
  const double half_fov = 0.5 * o.fovy_deg * kPi / 180;
  const double aspect = static_cast<double>(o.frame_width) / o.frame_height;
  // The sphere within the narrower field of view, with a margin and room for the caption.
  const double half = std::min(half_fov, std::atan(std::tan(half_fov) * aspect));
  constexpr double kCaptionShare = 0.2;  // of the frame's height, at the top
  camera.distance_m = radius / std::sin(half) / (1 - kCaptionShare) * 1.05;
  const double az = camera.azimuth_deg * kPi / 180, el = camera.elevation_deg * kPi / 180;
  const Vec3 forward(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  const Vec3 up = (Vec3::UnitZ() - forward.z() * forward).normalized();
  camera.lookat = box.center() + kCaptionShare * camera.distance_m * std::tan(half_fov) * up;
  return camera;
}

// The mesh with each triangle drawn from both sides too, so an open mesh's inside shows through
// its holes: the back face a copy 1e-4 of the mesh's size behind the front (MuJoCo takes every
// mesh's convex hull, which a flat mesh, a sheet or a polygon, would not have otherwise).
objects::TriangleMesh two_sided(const objects::TriangleMesh& mesh) {
  objects::TriangleMesh out = mesh;
  Eigen::AlignedBox3d box;
  for (const Vec3& v : mesh.vertices) box.extend(v);
  const double behind = 1e-4 * box.sizes().norm();
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    Vec3 shift = -behind * objects::triangle_normal(mesh, static_cast<int>(t));
    if (!shift.allFinite()) shift.setZero();  // a degenerate triangle
    const int base = static_cast<int>(out.vertices.size());
    for (int k : {0, 2, 1}) out.vertices.push_back(mesh.vertices[tri[k]] + shift);
    out.triangles.emplace_back(base, base + 1, base + 2);
  }
  return out;
}

}  // namespace

Rgba part_color(std::size_t p) {
  // Hues a golden-ratio turn apart: neighbours in part order never look alike.
  const double hue = std::fmod(0.61803398875 * static_cast<double>(p), 1.0) * 6;
  const double s = 0.7, v = 0.92;
  const int sector = static_cast<int>(hue) % 6;
  const double f = hue - std::floor(hue);
  const auto pv = static_cast<float>(v * (1 - s)), qv = static_cast<float>(v * (1 - s * f)),
             tv = static_cast<float>(v * (1 - s * (1 - f))), vv = static_cast<float>(v);
  switch (sector) {
    case 0:
      return {vv, tv, pv, 1};
    case 1:
      return {qv, vv, pv, 1};
    case 2:
      return {pv, vv, tv, 1};
    case 3:
      return {pv, qv, vv, 1};
    case 4:
      return {tv, pv, vv, 1};
    default:
      return {vv, pv, qv, 1};
  }
}

Image render_object_sheet(std::span<const ObjectSheetEntry> entries, const ObjectSheetOptions& o) {
  if (entries.empty()) fail("render_object_sheet", "no objects to show");
  if (o.frame_width <= 0 || o.frame_height <= 0 || o.columns <= 0)
    fail("render_object_sheet", "frame size {}x{} and columns {} must be positive", o.frame_width,
         o.frame_height, o.columns);
  std::vector<Image> panels;
  for (const ObjectSheetEntry& entry : entries) {
    if (!entry.object || entry.object->parts.empty())
      fail("render_object_sheet", "entry {} has no object or no parts", panels.size());
    const objects::ObjectModel& object = *entry.object;
    Eigen::AlignedBox3d box = object.bounds();
    objects::ObjectModel source;
    source.name = object.name + "_source";
    for (std::size_t m = 0; m < entry.source.size(); ++m) {
      if (entry.source[m].empty()) continue;
      source.parts.push_back({fmt::format("source_{}", m), "source", two_sided(entry.source[m])});
      for (const Vec3& v : entry.source[m].vertices) box.extend(v);
    }
    const CameraSpec camera = sheet_camera(box, o);
    RenderSceneOptions scene;
    scene.max_width = o.frame_width;
    scene.max_height = o.frame_height;
    scene.max_overlay_geoms = 0;

    // The source as it is, one neutral colour; without one, the parts' union in that colour.
    scene.part_colors = {Rgba{0.72f, 0.72f, 0.76f, 1.0f}};
    scene.part_faces = !source.parts.empty();
    const std::string name = fmt::format("{}\n{}", object.name, entry.caption);
    Image mesh_view;
    try {
      if (source.parts.empty()) fail(object.name, "no source mesh given");
      mesh_view = OffscreenRenderer(source, scene).render(camera, {}, name);
    } catch (const Error&) {
      // A source MuJoCo will not take still gets its panel: the parts' union, and why.
      scene.part_faces = false;
      mesh_view = OffscreenRenderer(object, scene)
                      .render(camera, {}, name + "\n(source not drawn, the parts' union)");
    }
    scene.part_colors.clear();
    for (std::size_t p = 0; p < object.parts.size(); ++p)
      scene.part_colors.push_back(part_color(p));
    scene.part_faces = false;
    const Image parts_view = OffscreenRenderer(object, scene)
                                 .render(camera, {}, fmt::format("{} parts", object.parts.size()));
    // The two halves side by side.
    Image panel;
    panel.width = 2 * o.frame_width;
    panel.height = o.frame_height;
    panel.rgb.resize(std::size_t(panel.width) * panel.height * 3);
    const std::size_t row = 3 * std::size_t(o.frame_width);
    for (int v = 0; v < o.frame_height; ++v) {
      std::memcpy(&panel.rgb[2 * row * v], mesh_view.pixel(0, v), row);
      std::memcpy(&panel.rgb[2 * row * v + row], parts_view.pixel(0, v), row);
    }
    panels.push_back(std::move(panel));
  }
  return tile_images(panels, std::min<int>(o.columns, static_cast<int>(panels.size())));
}

}  // namespace graspflow::render
