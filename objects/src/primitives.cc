#include "graspflow/objects/primitives.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include "graspflow/objects/mesh_import.h"

namespace graspflow::objects {
namespace {

// An object with no parts yet.
ObjectModel empty_object(const std::string& name, double density_kg_m3, double friction) {
  ObjectModel object;
  object.name = name;
  object.category = "primitive";
  object.density_kg_m3 = density_kg_m3;
  object.friction = friction;
  return object;
}

// Rounded as object files store coordinates, so a written object reads back bit for bit.
ConvexPart rounded_part(const std::string& name, const std::string& label,
                        std::vector<Vec3> points) {
  for (Vec3& p : points) p = round_to_file_precision(p);
  return {name, label, convex_hull(points)};
}

ObjectModel single_part_object(const std::string& name, std::vector<Vec3> points,
                               double density_kg_m3, double friction) {
  ObjectModel object = empty_object(name, density_kg_m3, friction);
  object.parts.push_back(rounded_part("body_0", "body", std::move(points)));
  object.update_mass();
  return object;
}

}  // namespace

ObjectModel make_box_object(const std::string& name, const Vec3& size_m, double density_kg_m3,
                            double friction) {
  std::vector<Vec3> corners;
  for (int i = 0; i < 8; ++i)
    corners.emplace_back((i & 1 ? 0.5 : -0.5) * size_m.x(), (i & 2 ? 0.5 : -0.5) * size_m.y(),
                         (i & 4 ? 0.5 : -0.5) * size_m.z());
  return single_part_object(name, corners, density_kg_m3, friction);
}

ObjectModel make_cylinder_object(const std::string& name, double radius_m, double height_m,
                                 int sides, double density_kg_m3, double friction) {
  std::vector<Vec3> points;
  for (int i = 0; i < sides; ++i) {
    const double angle = 2.0 * std::numbers::pi * i / sides;
    for (double z : {-0.5 * height_m, 0.5 * height_m})
      points.emplace_back(radius_m * std::cos(angle), radius_m * std::sin(angle), z);
  }
  return single_part_object(name, points, density_kg_m3, friction);
}

ObjectModel make_cup_object(const std::string& name, double outer_radius_m, double height_m,
                            double wall_m, double bottom_m, int sides, double mass_kg,
                            double density_kg_m3, double friction) {
  ObjectModel object = empty_object(name, density_kg_m3, friction);
  const double ro = outer_radius_m, ri = outer_radius_m - wall_m;
  // Vertices at half-step angles, so the flat faces of neighbouring segments meet exactly.
  auto angle = [&](int k) { return (2 * k + 1) * std::numbers::pi / sides; };
  auto add_part = [&](const std::string& part, std::vector<Vec3> points) {
    object.parts.push_back(
        rounded_part(part, part == "bottom" ? "bottom" : "wall", std::move(points)));
  };
  std::vector<Vec3> disc;
  for (int k = 0; k < sides; ++k)
    for (double z : {0.0, bottom_m})
      disc.emplace_back(ro * std::cos(angle(k)), ro * std::sin(angle(k)), z);
  add_part("bottom", disc);
  for (int k = 0; k < sides; ++k) {
    std::vector<Vec3> segment;
    for (int j : {k - 1, k})
      for (double r : {ri, ro})
        for (double z : {bottom_m, height_m})
          segment.emplace_back(r * std::cos(angle(j)), r * std::sin(angle(j)), z);
    add_part(fmt::format("wall_{}", k), segment);
  }
  object.update_mass();
  if (mass_kg > 0) set_object_mass(object, mass_kg);
  return object;
}

TriangleMesh revolved_cup_mesh(double outer_radius_m, double height_m, double wall_m,
                               double bottom_m, int sides) {
  const double r = outer_radius_m, h = height_m;
  const int n = sides;
  const std::vector<std::pair<double, double>> profile{
      {0, 0}, {r, 0}, {r, h}, {r - wall_m, h}, {r - wall_m, bottom_m}, {0, bottom_m}};
  TriangleMesh mesh;
  std::vector<std::vector<int>> ids(profile.size());
  for (std::size_t i = 0; i < profile.size(); ++i) {
    const auto [pr, pz] = profile[i];
    for (int k = 0; k < (pr == 0 ? 1 : n); ++k) {  // a point on the axis is one vertex
      ids[i].push_back(int(mesh.vertices.size()));
      const double a = 2 * std::numbers::pi * k / n;
      mesh.vertices.emplace_back(pr * std::cos(a), pr * std::sin(a), pz);
    }
  }
  auto id = [&](std::size_t i, int k) { return ids[i].size() == 1 ? ids[i][0] : ids[i][k % n]; };
  for (std::size_t i = 0; i < profile.size(); ++i) {
    const std::size_t j = (i + 1) % profile.size();
    for (int k = 0; k < n; ++k) {
      const int a = id(i, k), b = id(j, k), c = id(j, k + 1), d = id(i, k + 1);
      if (a != d) mesh.triangles.emplace_back(a, d, c);
      if (b != c) mesh.triangles.emplace_back(a, c, b);
    }
  }
  if (mass_properties(mesh, 1).volume_m3 < 0)
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  return mesh;
}

void set_object_mass(ObjectModel& object, double mass_kg) {
  object.update_mass();
  object.density_kg_m3 = mass_kg / object.mass.volume_m3;
  object.update_mass();
}

}  // namespace graspflow::objects
