// The decomposition checked for grasping (check_decomposition, convex_width): the mesh's surface
// to the parts' union, and thin parts, on a thin-walled cup, a rod and a plate, with bounds from
// their geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "graspflow/objects/mesh_import.h"
#include "graspflow/objects/primitives.h"

namespace graspflow::objects {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(DecompositionCheck, ARodIsOnePartAsWideAsItsSection) {
  // A 6 mm rod, 12 cm long, as a 16-sided prism: its width across faces is 2 r cos(pi / 16).
  const double r = 0.003;
  const ObjectModel rod = make_cylinder_object("rod", r, 0.12, 16);
  const TriangleMesh& hull = rod.parts.at(0).hull;
  EXPECT_NEAR(convex_width(hull), 2 * r * std::cos(kPi / 16), 1e-9);
  const DecompositionCheck check = check_decomposition(std::span(&hull, 1), hull, 4000);
  // The part is the mesh: every point of its surface is on the union's boundary.
  EXPECT_LT(check.mesh_to_parts_max_m, 1e-9);
  EXPECT_EQ(check.thin_parts, 0u);  // 5.9 mm > the 3 mm wall
  EXPECT_EQ(check.samples, 4000u);
}

TEST(DecompositionCheck, APlateThinnerThanAWallIsFlagged) {
  const ObjectModel plate = make_box_object("plate", Vec3(0.10, 0.08, 0.002));
  const TriangleMesh& hull = plate.parts.at(0).hull;
  EXPECT_NEAR(convex_width(hull), 0.002, 1e-9);
  const DecompositionCheck check = check_decomposition(std::span(&hull, 1), hull, 2000);
  EXPECT_EQ(check.thin_parts, 1u);
  EXPECT_NEAR(check.thinnest_part_m, 0.002, 1e-9);
  // The same plate as two halves, side by side: the shared face is inside the union and the
  // plate's own surface is still all on its boundary.
  const ObjectModel half = make_box_object("half", Vec3(0.05, 0.08, 0.002));
  std::vector<TriangleMesh> halves(2, half.parts.at(0).hull);
  for (Vec3& v : halves[0].vertices) v.x() -= 0.025;
  for (Vec3& v : halves[1].vertices) v.x() += 0.025;
  const DecompositionCheck split = check_decomposition(halves, hull, 2000);
  EXPECT_LT(split.mesh_to_parts_max_m, 1e-9);
  EXPECT_EQ(split.thin_parts, 2u);
}

TEST(DecompositionCheck, AThinWalledCupKeepsItsCavityAndItsWall) {
  // Inner radius 3.5 cm, 3 mm wall and bottom, 8 cm tall, 48 sides.
  const double r_in = 0.035, wall = 0.003, h = 0.08;
  const int n = 48;
  const TriangleMesh cup = revolved_cup_mesh(r_in + wall, h, wall, wall, n);
  DecompositionReport report;
  const std::vector<TriangleMesh> parts = decompose_convex(cup, DecompositionOptions{}, &report);
  const DecompositionCheck check = check_decomposition(parts, cup, 20000);
  // The parts cover the solid (decompose_convex: hulls of the solid clipped to disjoint cells),
  // so a point of the cup's surface is outside no part. One on the outer wall or the bottom is on
  // the union's boundary (their surfaces are convex: the hulls keep them); one on the inner wall
  // or the inner bottom lies inside a part at most the wall's thickness from the outer surface,
  // or nearer where the part's chord passes it. The check finds the union's boundary there by
  // its samples, about sqrt(area / samples) apart. A lost piece of wall would read farther.
  const double area = 2 * kPi * (r_in + wall) * h + 2 * kPi * r_in * (h - wall) +
                      kPi * (r_in + wall) * (r_in + wall) + kPi * r_in * r_in;
  const double spacing = std::sqrt(area / 20000);
  EXPECT_LT(check.mesh_to_parts_max_m, wall + spacing) << report.part_count << " parts";
  EXPECT_LT(check.mesh_to_parts_mean_m, 0.5 * wall);
  // The way back: the cavity stays empty (a filled one reads 0.9 r_in or more, below).
  EXPECT_LT(report.max_surface_deviation_m, 0.25 * r_in);
  // A wall part spans the wall's thickness, except where a cut leaves a sliver (on this cup, cuts
  // 1.25 mm apart, 8 cm over the resolution's 64, leave some): the check counts those and finds
  // the thinnest, as a part-by-part measurement does.
  std::size_t thin = 0;
  double thinnest = 1;
  for (const TriangleMesh& p : parts) {
    thinnest = std::min(thinnest, convex_width(p));
    thin += convex_width(p) < kThinnestHeldWallM;
  }
  EXPECT_EQ(check.thin_parts, thin);
  EXPECT_DOUBLE_EQ(check.thinnest_part_m, thinnest);
  EXPECT_GT(check.thinnest_part_m, 0);
  std::printf(
      "cup: %zu parts, mesh to parts max %.3f mm mean %.3f mm, parts to mesh %.3f mm, "
      "thinnest %.2f mm, %zu thin\n",
      parts.size(), 1000 * check.mesh_to_parts_max_m, 1000 * check.mesh_to_parts_mean_m,
      1000 * report.max_surface_deviation_m, 1000 * check.thinnest_part_m, check.thin_parts);
}

TEST(DecompositionCheck, AnOffsetPartReadsItsOffsetExactly) {
  // A wrap's 0.2 mm offset: a 5 cm cube inside its part, a 5.04 cm cube. Each point of the
  // cube's faces is 0.2 mm from the part's parallel face and no nearer to another: exact, not
  // the samples' spacing (~0.9 mm here).
  const ObjectModel cube = make_box_object("cube", Vec3(0.05, 0.05, 0.05));
  const ObjectModel part = make_box_object("part", Vec3(0.0504, 0.0504, 0.0504));
  const DecompositionCheck check =
      check_decomposition(std::span(&part.parts.at(0).hull, 1), cube.parts.at(0).hull, 20000);
  EXPECT_NEAR(check.mesh_to_parts_max_m, 0.0002, 1e-9);
  EXPECT_NEAR(check.mesh_to_parts_mean_m, 0.0002, 1e-9);
}

TEST(DecompositionCheck, ALostHandleReadsAsFarAsItReaches) {
  // Source: a 4 cm cube and a 3 x 1 x 1 cm handle from its +x face; parts: the cube alone. The
  // handle's end face is 3 cm from the cube everywhere: the largest distance, exactly.
  ObjectModel body = make_box_object("body", Vec3(0.04, 0.04, 0.04));
  ObjectModel handle = make_box_object("handle", Vec3(0.03, 0.01, 0.01));
  TriangleMesh source = body.parts.at(0).hull;
  TriangleMesh bar = handle.parts.at(0).hull;
  for (Vec3& v : bar.vertices) v.x() += 0.035;
  source.append(bar);
  const TriangleMesh& cube = body.parts[0].hull;
  const DecompositionCheck check = check_decomposition(std::span(&cube, 1), source, 20000);
  EXPECT_NEAR(check.mesh_to_parts_max_m, 0.03, 1e-9);
  // Mean: the handle's share of the area (14 of 110 cm^2) at its mean distance (1.5 cm on the
  // sides, 3 cm on the end), the cube's at 0: (12 x 1.5 + 3) / 110 cm = 1.91 mm.
  EXPECT_NEAR(check.mesh_to_parts_mean_m, 0.00191, 0.0002);
}

TEST(DecompositionCheck, AFilledCavityReadsAsDeepTheOtherWay) {
  // The cup's convex hull as its one part: the cavity is filled. Its inner wall stays within the
  // wall's 3 mm of the hull's side (so mesh to parts is small), but the hull's top cap is far
  // from the cup: its centre is the rim's inner radius away (surface_deviation, the way back).
  const double r_in = 0.035, wall = 0.003, h = 0.08;
  const TriangleMesh cup = revolved_cup_mesh(r_in + wall, h, wall, wall, 48);
  const TriangleMesh hull = convex_hull(cup.vertices);
  const DecompositionCheck check = check_decomposition(std::span(&hull, 1), cup, 20000);
  EXPECT_LT(check.mesh_to_parts_max_m, wall + 0.002);
  const SurfaceDeviation back = surface_deviation(std::span(&hull, 1), cup, 20000);
  EXPECT_GT(back.max_m, 0.9 * r_in);
  EXPECT_LT(back.max_m, r_in + 1e-9);
}

}  // namespace
}  // namespace graspflow::objects
