#include "graspflow/objects/object_generator.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "graspflow/core/error.h"
#include "graspflow/core/rng.h"
#include "graspflow/objects/mesh_import.h"

namespace graspflow::objects {
namespace {

constexpr double kPi = std::numbers::pi;

// Collects parts, naming each "<label>_<k>".
class PartList {
 public:
  void add(const std::string& label, std::vector<Vec3> points) {
    const int k = counts_[label]++;
    parts_.push_back({fmt::format("{}_{}", label, k), label, std::move(points)});
  }
  struct Raw {
    std::string name, label;
    std::vector<Vec3> points;
  };
  std::vector<Raw>& parts() { return parts_; }

 private:
  std::map<std::string, int> counts_;
  std::vector<Raw> parts_;
};

// The 8 corners of an axis-aligned box [lo, hi].
std::vector<Vec3> box(const Vec3& lo, const Vec3& hi) {
  std::vector<Vec3> p;
  for (int i = 0; i < 8; ++i)
    p.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  return p;
}

// Rectangle of size (wy, wz) centred on (x, 0, 0), in the plane x = const.
void add_rect_x(std::vector<Vec3>& p, double x, double wy, double wz, double y0 = 0,
                double z0 = 0) {
  for (int i = 0; i < 4; ++i)
    p.emplace_back(x, y0 + (i & 1 ? 0.5 : -0.5) * wy, z0 + (i & 2 ? 0.5 : -0.5) * wz);
}

// Angle of the k-th polygon vertex: vertices sit at odd multiples of pi/n, so a flat face of
// the polygon faces +x (handles attach to it without overlapping the neighbouring faces).
double vertex_angle(int k, int n) { return (2 * k + 1) * kPi / n; }

// Regular n-gon frustum about the z axis from (r0, z0) to (r1, z1).
std::vector<Vec3> frustum(double r0, double z0, double r1, double z1, int n) {
  std::vector<Vec3> p;
  for (int k = 0; k < n; ++k) {
    const double a = vertex_angle(k, n);
    p.emplace_back(r0 * std::cos(a), r0 * std::sin(a), z0);
    p.emplace_back(r1 * std::cos(a), r1 * std::sin(a), z1);
  }
  return p;
}

// Segment k of an n-segment ring about z between heights z0 and z1, inner/outer radii given at
// each height. The segment lies in the wedge between vertex angles k-1 and k, so neighbouring
// segments and stacked bands only touch.
std::vector<Vec3> ring_segment(int k, int n, double ri0, double ro0, double z0, double ri1,
                               double ro1, double z1) {
  std::vector<Vec3> p;
  for (double a : {vertex_angle(k - 1, n), vertex_angle(k, n)}) {
    const double c = std::cos(a), s = std::sin(a);
    for (auto [r, z] : {std::pair{ri0, z0}, {ro0, z0}, {ri1, z1}, {ro1, z1}})
      p.emplace_back(r * c, r * s, z);
  }
  return p;
}

// Half ring in the xz plane centred at (x0, 0, zc), from angle -pi/2 to pi/2 (bulging to +x),
// split into m segments; width w along y. Used for mug handles.
void add_half_ring(PartList& parts, const std::string& label, double x0, double zc, double r_in,
                   double r_out, double w, int m) {
  for (int j = 0; j < m; ++j) {
    std::vector<Vec3> p;
    for (double a : {-kPi / 2 + kPi * j / m, -kPi / 2 + kPi * (j + 1) / m})
      for (double r : {r_in, r_out})
        for (double y : {-w / 2, w / 2})
          p.emplace_back(x0 + std::max(0.0, r * std::cos(a)), y, zc + r * std::sin(a));
    parts.add(label, std::move(p));
  }
}

void transform_points(std::vector<Vec3>& points, const Pose& X) {
  for (Vec3& p : points) p = X * p;
}

// --- categories -------------------------------------------------------------------------------

void make_box(Rng& rng, PartList& parts) {
  const Vec3 size(rng.uniform(0.05, 0.15), rng.uniform(0.04, 0.10), rng.uniform(0.03, 0.08));
  parts.add("body", box(-size / 2, size / 2));
}

void make_cylinder(Rng& rng, PartList& parts) {
  const double r = rng.uniform(0.02, 0.045), h = rng.uniform(0.06, 0.20);
  parts.add("body", frustum(r, 0, r, h, 32));
}

void make_bottle(Rng& rng, PartList& parts) {
  const int n = 24;
  const double r = rng.uniform(0.03, 0.045), h_body = rng.uniform(0.12, 0.19);
  const double h_shoulder = rng.uniform(0.025, 0.04);
  const double r_neck = rng.uniform(0.011, 0.016), h_neck = rng.uniform(0.02, 0.035);
  const double r_cap = r_neck + rng.uniform(0.001, 0.003), h_cap = rng.uniform(0.012, 0.02);
  double z = 0;
  parts.add("body", frustum(r, z, r, z + h_body, n));
  z += h_body;
  parts.add("shoulder", frustum(r, z, r_neck, z + h_shoulder, n));
  z += h_shoulder;
  parts.add("neck", frustum(r_neck, z, r_neck, z + h_neck, n));
  z += h_neck;
  parts.add("cap", frustum(r_cap, z, r_cap, z + h_cap, n));
}

// A round vessel: a bottom disc and `bands` stacked rings of n wall segments following the
// outer radius profile r_outer(s), s in [0, 1] from the bottom to the rim.
template <class Profile>
void add_vessel(PartList& parts, int n, int bands, double height, double wall, double bottom,
                Profile r_outer) {
  parts.add("bottom", frustum(r_outer(0.0), 0, r_outer(0.0), bottom, n));
  for (int b = 0; b < bands; ++b) {
    const double s0 = double(b) / bands, s1 = double(b + 1) / bands;
    const double z0 = bottom + s0 * (height - bottom), z1 = bottom + s1 * (height - bottom);
    const double ro0 = r_outer(s0), ro1 = r_outer(s1);
    for (int k = 0; k < n; ++k)
      parts.add("wall", ring_segment(k, n, ro0 - wall, ro0, z0, ro1 - wall, ro1, z1));
  }
}

void make_mug(Rng& rng, PartList& parts) {
  const int n = 16;
  const double r = rng.uniform(0.036, 0.045), h = rng.uniform(0.085, 0.11);
  const double wall = rng.uniform(0.004, 0.006), bottom = rng.uniform(0.006, 0.01);
  add_vessel(parts, n, 1, h, wall, bottom, [r](double) { return r; });
  // The handle's ends rest on the flat wall face at x = apothem.
  const double apothem = r * std::cos(kPi / n);
  const double zc = rng.uniform(0.45, 0.6) * h;
  const double r_out = std::min({rng.uniform(0.028, 0.038), zc - 0.1 * h, 0.95 * h - zc});
  const double thickness = rng.uniform(0.007, 0.01);
  const double width = std::min(rng.uniform(0.010, 0.014), 1.9 * r * std::sin(kPi / n));
  add_half_ring(parts, "handle", apothem, zc, r_out - thickness, r_out, width, 6);
}

void make_bowl(Rng& rng, PartList& parts) {
  const double r_top = rng.uniform(0.06, 0.085), h = rng.uniform(0.05, 0.075);
  const double r_base = rng.uniform(0.45, 0.6) * r_top;
  const double wall = rng.uniform(0.004, 0.006), bottom = rng.uniform(0.005, 0.008);
  add_vessel(parts, 16, 4, h, wall, bottom,
             [=](double s) { return r_base + (r_top - r_base) * std::sin(s * kPi / 2); });
}

void make_pan(Rng& rng, PartList& parts) {
  const int n = 16;
  const double r = rng.uniform(0.09, 0.13), h = rng.uniform(0.035, 0.055);
  const double wall = rng.uniform(0.004, 0.006), bottom = rng.uniform(0.004, 0.006);
  add_vessel(parts, n, 1, h, wall, bottom, [r](double) { return r; });
  // Handle: a narrow neck on the flat wall face at +x, then a wider grip.
  const double apothem = r * std::cos(kPi / n);
  const double thick = rng.uniform(0.012, 0.018), top = h - rng.uniform(0.003, 0.008);
  const double neck_len = rng.uniform(0.03, 0.045), grip_len = rng.uniform(0.12, 0.16);
  const double neck_w = rng.uniform(0.016, 0.022), grip_w = rng.uniform(0.024, 0.032);
  parts.add("handle",
            box({apothem, -neck_w / 2, top - thick}, {apothem + neck_len, neck_w / 2, top}));
  parts.add("handle", box({apothem + neck_len, -grip_w / 2, top - thick},
                          {apothem + neck_len + grip_len, grip_w / 2, top}));
}

void make_hammer(Rng& rng, PartList& parts) {
  // Handle along +x, head across it (along y) at the far end.
  const double len = rng.uniform(0.22, 0.28), wy = rng.uniform(0.022, 0.03);
  const double wz = rng.uniform(0.016, 0.022);
  std::vector<Vec3> handle;
  add_rect_x(handle, 0, wy, wz);
  add_rect_x(handle, len, 0.8 * wy, 0.8 * wz);  // tapers towards the head
  parts.add("handle", std::move(handle));
  const double head_x = rng.uniform(0.025, 0.035), head_z = rng.uniform(0.022, 0.03);
  const double face_len = rng.uniform(0.04, 0.06), claw_len = rng.uniform(0.04, 0.06);
  parts.add("head", box({len, 0, -head_z / 2}, {len + head_x, face_len, head_z / 2}));
  // Claw: tapers away from the handle to a thin edge.
  std::vector<Vec3> claw = box({len, -0.3 * claw_len, -head_z / 2}, {len + head_x, 0, head_z / 2});
  for (double x : {len + 0.25 * head_x, len + 0.75 * head_x})
    for (double z : {-0.3 * head_z, 0.3 * head_z}) claw.emplace_back(x, -claw_len, z);
  parts.add("head", std::move(claw));
}

void make_spatula(Rng& rng, PartList& parts) {
  const double len = rng.uniform(0.13, 0.18), wy = rng.uniform(0.018, 0.025);
  const double wz = rng.uniform(0.010, 0.016);
  parts.add("handle", box({0, -wy / 2, -wz / 2}, {len, wy / 2, wz / 2}));
  const double neck_len = rng.uniform(0.03, 0.05), blade_t = rng.uniform(0.002, 0.004);
  const double base_w = rng.uniform(0.03, 0.045), tip_w = rng.uniform(0.06, 0.09);
  const double blade_len = rng.uniform(0.07, 0.10);
  std::vector<Vec3> neck;
  add_rect_x(neck, len, wy, wz);
  add_rect_x(neck, len + neck_len, base_w, blade_t);
  parts.add("neck", std::move(neck));
  std::vector<Vec3> blade;
  add_rect_x(blade, len + neck_len, base_w, blade_t);
  add_rect_x(blade, len + neck_len + blade_len, tip_w, blade_t);
  parts.add("blade", std::move(blade));
}

void make_fork(Rng& rng, PartList& parts) {
  const double len = rng.uniform(0.10, 0.13), wy = rng.uniform(0.012, 0.018);
  const double t = rng.uniform(0.003, 0.005);
  parts.add("handle", box({0, -wy / 2, -t / 2}, {len, wy / 2, t / 2}));
  const double neck_len = rng.uniform(0.03, 0.04), head_w = rng.uniform(0.022, 0.028);
  std::vector<Vec3> neck;
  add_rect_x(neck, len, wy, t);
  add_rect_x(neck, len + neck_len, head_w, t);
  parts.add("neck", std::move(neck));
  // Four tines and three gaps across the head's width.
  const double gap_ratio = rng.uniform(0.5, 0.8), tine_len = rng.uniform(0.035, 0.05);
  const double tine_w = head_w / (4 + 3 * gap_ratio), x0 = len + neck_len;
  for (int i = 0; i < 4; ++i) {
    const double y0 = -head_w / 2 + i * tine_w * (1 + gap_ratio);
    parts.add("tines", box({x0, y0, -t / 2}, {x0 + tine_len, y0 + tine_w, t / 2}));
  }
}

void make_scissors(Rng& rng, PartList& parts) {
  // Two halves in two stacked layers (so they cross at the pivot without overlapping), each a
  // blade along +x from the pivot, a shank along -x and a finger loop, turned by +-half_angle.
  const double t = rng.uniform(0.003, 0.005), blade_len = rng.uniform(0.07, 0.11);
  const double blade_w = rng.uniform(0.012, 0.018), shank_len = rng.uniform(0.015, 0.025);
  const double loop_r = rng.uniform(0.013, 0.018), loop_w = rng.uniform(0.004, 0.006);
  const double half_angle = rng.uniform(0.05, 0.25);
  const int n = 10;
  const double apothem = loop_r * std::cos(kPi / n);
  const double shank_w = std::min(rng.uniform(0.006, 0.008), 1.9 * loop_r * std::sin(kPi / n));
  for (int half = 0; half < 2; ++half) {
    const double z0 = half * t, z1 = z0 + t;
    const Pose X(Eigen::AngleAxisd(half == 0 ? half_angle : -half_angle, Vec3::UnitZ()));
    std::vector<Vec3> blade;
    for (double z : {z0, z1}) {
      blade.emplace_back(0, -blade_w / 2, z);
      blade.emplace_back(0, blade_w / 2, z);
      blade.emplace_back(blade_len, -0.0015, z);
      blade.emplace_back(blade_len, 0.0015, z);
    }
    transform_points(blade, X);
    parts.add("blade", std::move(blade));
    std::vector<Vec3> shank = box({-shank_len, -shank_w / 2, z0}, {0, shank_w / 2, z1});
    transform_points(shank, X);
    parts.add("shank", std::move(shank));
    // Loop centred so its flat +x face touches the shank's end.
    const Pose X_loop = X * Pose(Eigen::Translation3d(-shank_len - apothem, 0, 0));
    for (int k = 0; k < n; ++k) {
      std::vector<Vec3> seg =
          ring_segment(k, n, loop_r - loop_w, loop_r, z0, loop_r - loop_w, loop_r, z1);
      transform_points(seg, X_loop);
      parts.add("loop", std::move(seg));
    }
  }
}

using Maker = void (*)(Rng&, PartList&);

struct CategoryEntry {
  CategoryInfo info;
  Maker make;
};

const std::vector<CategoryEntry>& registry() {
  // Size ranges follow from each maker's parameter ranges (x, y, z of the bounding box, m).
  static const std::vector<CategoryEntry> entries{
      {{"mug", {0.09, 0.07, 0.084}, {0.135, 0.09, 0.111}, {"wall", "bottom", "handle"}}, make_mug},
      {{"hammer", {0.24, 0.08, 0.022}, {0.32, 0.12, 0.03}, {"handle", "head"}}, make_hammer},
      {{"bottle", {0.058, 0.058, 0.17}, {0.09, 0.09, 0.29}, {"body", "neck", "cap"}}, make_bottle},
      {{"box", {0.05, 0.04, 0.03}, {0.15, 0.10, 0.08}, {"body"}}, make_box},
      {{"cylinder", {0.039, 0.039, 0.06}, {0.09, 0.09, 0.20}, {"body"}}, make_cylinder},
      {{"scissors", {0.10, 0.02, 0.006}, {0.18, 0.07, 0.01}, {"blade", "loop"}}, make_scissors},
      {{"spatula", {0.23, 0.06, 0.01}, {0.33, 0.09, 0.016}, {"handle", "blade"}}, make_spatula},
      {{"fork", {0.165, 0.022, 0.003}, {0.22, 0.028, 0.005}, {"handle", "tines"}}, make_fork},
      {{"pan", {0.32, 0.17, 0.035}, {0.47, 0.26, 0.055}, {"wall", "bottom", "handle"}}, make_pan},
      {{"bowl", {0.115, 0.115, 0.05}, {0.17, 0.17, 0.075}, {"wall", "bottom"}}, make_bowl},
  };
  return entries;
}

const CategoryEntry& entry(const std::string& category) {
  for (const auto& e : registry())
    if (e.info.name == category) return e;
  fail("object category", "unknown category '{}' (known: {})", category,
       fmt::join(object_categories(), ", "));
}

std::size_t category_index(const std::string& category) {
  const auto& all = object_categories();
  return static_cast<std::size_t>(std::find(all.begin(), all.end(), category) - all.begin());
}

}  // namespace

const std::vector<std::string>& object_categories() {
  static const std::vector<std::string> names{"mug",      "hammer",  "bottle", "box", "cylinder",
                                              "scissors", "spatula", "fork",   "pan", "bowl"};
  return names;
}

const CategoryInfo& category_info(const std::string& category) { return entry(category).info; }

void check_object_set_config(const ObjectSetConfig& config) {
  validate_config(config);
  if (config.categories.empty()) fail("categories", "must list at least one category");
  const std::vector<std::string>& known = object_categories();
  for (std::size_t i = 0; i < config.categories.size(); ++i) {
    if (std::find(known.begin(), known.end(), config.categories[i]) == known.end())
      fail("categories", "unknown category '{}' (known: {})", config.categories[i],
           fmt::join(known, ", "));
    for (std::size_t j = 0; j < i; ++j)
      if (config.categories[j] == config.categories[i])
        fail("categories", "'{}' is listed twice", config.categories[i]);
  }
  if (config.unseen_per_category > config.instances_per_category)
    fail("unseen_per_category", "{} exceeds instances_per_category ({})",
         config.unseen_per_category, config.instances_per_category);
}

ObjectModel generate_object(const std::string& category, int instance, std::uint64_t seed) {
  const CategoryEntry& e = entry(category);
  if (instance < 0 || instance > 999)
    fail("generate_object", "instance {} not in [0, 999]", instance);
  ObjectModel object;
  object.name = fmt::format("{}_{:03}", category, instance);
  object.category = category;
  object.instance_seed =
      Rng(seed, {category_index(category), static_cast<std::uint64_t>(instance)}).next_u64();
  Rng rng(object.instance_seed, {});
  PartList parts;
  e.make(rng, parts);

  // Centre on the bounding box, then round to the OBJ file's precision and hull.
  Eigen::AlignedBox3d bounds;
  for (const auto& part : parts.parts())
    for (const Vec3& p : part.points) bounds.extend(p);
  const Vec3 centre = bounds.center();
  for (auto& part : parts.parts()) {
    for (Vec3& p : part.points) p = round_to_file_precision(Vec3(p - centre));
    object.parts.push_back({part.name, part.label, convex_hull(part.points)});
  }
  object.update_mass();
  return object;
}

std::vector<ObjectModel> generate_object_set(const ObjectSetConfig& config) {
  check_object_set_config(config);
  std::vector<ObjectModel> objects;
  for (const std::string& category : config.categories) {
    for (int i = 0; i < config.instances_per_category; ++i) {
      ObjectModel object = generate_object(category, i, config.seed);
      object.split =
          i >= config.instances_per_category - config.unseen_per_category ? "unseen" : "train";
      object.density_kg_m3 = config.density_kg_m3;
      object.friction = config.friction;
      object.update_mass();
      objects.push_back(std::move(object));
    }
  }
  return objects;
}

}  // namespace graspflow::objects
