// The object module: mass properties against closed forms, the generated set (parts, sizes,
// labels, determinism), object files, mesh import of each format, convex decomposition and the
// bad inputs of `graspflow objects`.
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include "graspflow/core/config.h"
#include "graspflow/core/error.h"
#include "graspflow/core/rng.h"
#include "graspflow/objects/mesh_import.h"
#include "graspflow/objects/object_generator.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/primitives.h"
#include "test_support.h"

namespace graspflow::objects {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;

// --- helpers ------------------------------------------------------------------------------------

using graspflow::testing::read_bytes;
using graspflow::testing::run_graspflow;
using graspflow::testing::TempDir;

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

std::size_t file_count(const fs::path& dir) {
  if (!fs::exists(dir)) return 0;
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), {}));
}

TriangleMesh box_mesh(const Vec3& lo, const Vec3& hi) {
  std::vector<Vec3> corners;
  for (int i = 0; i < 8; ++i)
    corners.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  return convex_hull(corners);
}

// Regular n-gon prism about z, circumradius r, z in [0, h].
TriangleMesh prism_mesh(double r, double h, int n) {
  std::vector<Vec3> points;
  for (int k = 0; k < n; ++k)
    for (double z : {0.0, h})
      points.emplace_back(r * std::cos(2 * kPi * k / n), r * std::sin(2 * kPi * k / n), z);
  return convex_hull(points);
}

// Closed mesh of a union of unit cells (i, j, k) of size `cell` (m): boundary faces only.
TriangleMesh voxel_mesh(const std::vector<Eigen::Vector3i>& cells, double cell) {
  std::set<std::array<int, 3>> filled;
  for (const auto& c : cells) filled.insert({c.x(), c.y(), c.z()});
  TriangleMesh mesh;
  std::map<std::array<int, 3>, int> index;
  auto vertex = [&](std::array<int, 3> g) {
    auto [it, inserted] = index.emplace(g, int(mesh.vertices.size()));
    if (inserted) mesh.vertices.emplace_back(g[0] * cell, g[1] * cell, g[2] * cell);
    return it->second;
  };
  for (const auto& c : filled)
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) {
        std::array<int, 3> n = c;
        n[axis] += side ? 1 : -1;
        if (filled.count(n)) continue;
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        std::array<std::array<int, 3>, 4> q;
        for (int i = 0; i < 4; ++i) {
          q[i] = c;
          q[i][axis] += side;
          q[i][u] += (i == 1 || i == 2);
          q[i][v] += (i >= 2);
        }
        // (u, v) is right-handed with axis: counter-clockwise seen from +axis.
        int a = vertex(q[0]), b = vertex(q[1]), cc = vertex(q[2]), d = vertex(q[3]);
        if (side == 0) std::swap(b, d);
        mesh.triangles.emplace_back(a, b, cc);
        mesh.triangles.emplace_back(a, cc, d);
      }
  return mesh;
}

// An L: 4 x 1 x 1 cells plus 1 x 1 x 3 more cells standing on one end (1 cm cells).
TriangleMesh l_shape() {
  std::vector<Eigen::Vector3i> cells;
  for (int i = 0; i < 4; ++i) cells.emplace_back(i, 0, 0);
  for (int k = 1; k < 4; ++k) cells.emplace_back(0, 0, k);
  return voxel_mesh(cells, 0.01);
}

// A square cup: 6 x 6 x 5 cells with a 4 x 4 x 4 cavity open at the top (1 cm cells).
TriangleMesh cup_shape() {
  std::vector<Eigen::Vector3i> cells;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 5; ++k)
        if (!(i >= 1 && i <= 4 && j >= 1 && j <= 4 && k >= 1)) cells.emplace_back(i, j, k);
  return voxel_mesh(cells, 0.01);
}

// A thin-walled cup like a real scan: the revolved profile of `revolved_cup_mesh`
// (objects/primitives.h) (inner radius r_in, wall, height h, bottom thickness) in n steps, every
// vertex moved by up to `jitter_m` along each axis by a seeded Rng (closed and consistently
// oriented still).
TriangleMesh irregular_cup(double r_in, double wall, double h, double bottom, int n,
                           double jitter_m, std::uint64_t seed) {
  TriangleMesh mesh = revolved_cup_mesh(r_in + wall, h, wall, bottom, n);
  Rng rng(seed, {});
  for (Vec3& v : mesh.vertices)
    v += Vec3(rng.uniform(-jitter_m, jitter_m), rng.uniform(-jitter_m, jitter_m),
              rng.uniform(-jitter_m, jitter_m));
  return mesh;
}

// Outward planes of a convex part.
struct Planes {
  std::vector<Vec3> n;
  std::vector<double> d;
  double distance(const Vec3& p) const {  // > 0 outside
    double worst = -1e300;
    for (std::size_t i = 0; i < n.size(); ++i) worst = std::max(worst, n[i].dot(p) - d[i]);
    return worst;
  }
};
Planes planes_of(const TriangleMesh& hull) {
  Planes planes;
  for (std::size_t t = 0; t < hull.triangles.size(); ++t) {
    const Vec3 n = triangle_normal(hull, int(t));
    planes.n.push_back(n);
    planes.d.push_back(n.dot(hull.vertices[hull.triangles[t][0]]));
  }
  return planes;
}

// Points inside a convex part, by rejection in its bounding box.
std::vector<Vec3> sample_inside(const TriangleMesh& hull, const Planes& planes, Rng& rng, int n) {
  const Eigen::AlignedBox3d box = hull.bounds();
  std::vector<Vec3> points;
  for (int tries = 0; tries < 100 * n && int(points.size()) < n; ++tries) {
    const Vec3 p(rng.uniform(box.min().x(), box.max().x()),
                 rng.uniform(box.min().y(), box.max().y()),
                 rng.uniform(box.min().z(), box.max().z()));
    if (planes.distance(p) < 0) points.push_back(p);
  }
  return points;
}

const std::vector<ObjectModel>& default_set() {
  static const std::vector<ObjectModel> set = generate_object_set(ObjectSetConfig{});
  return set;
}

// Runs the graspflow binary; returns the exit status, stderr in `err`.
int run_cli(const std::string& args, std::string* err) {
  return graspflow::testing::run_graspflow(args, err);
}

// --- mass properties against closed forms -------------------------------------------------------

TEST(MassProperties, BoxMatchesClosedForm) {
  const double a = 0.1, b = 0.06, c = 0.04, rho = 150;
  const MassProperties m =
      mass_properties(box_mesh({0.01, 0.02, 0.03}, {0.01 + a, 0.02 + b, 0.03 + c}), rho);
  const double mass = rho * a * b * c;
  EXPECT_NEAR(m.volume_m3, a * b * c, 1e-15);
  EXPECT_NEAR(m.mass_kg, mass, 1e-13);
  EXPECT_TRUE(m.com.isApprox(Vec3(0.01 + a / 2, 0.02 + b / 2, 0.03 + c / 2), 1e-12));
  const Mat3 expected =
      Vec3(mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12)
          .asDiagonal();
  EXPECT_LT((m.inertia_about_com - expected).norm(), 1e-9 * expected.norm());
}

TEST(MassProperties, PrismMatchesClosedFormAndApproachesTheCylinder) {
  const double r = 0.03, h = 0.12, rho = 150;
  for (int n : {8, 32, 128}) {
    const MassProperties m = mass_properties(prism_mesh(r, h, n), rho);
    const double theta = 2 * kPi / n;
    const double area = 0.5 * n * r * r * std::sin(theta);
    const double mass = rho * area * h;
    // Polar second moment of a regular polygon: A r^2 (2 + cos theta) / 6.
    const double iz = mass * r * r * (2 + std::cos(theta)) / 6;
    const double ix = iz / 2 + mass * h * h / 12;
    EXPECT_NEAR(m.volume_m3, area * h, 1e-12 * area * h) << n;
    EXPECT_LT((m.com - Vec3(0, 0, h / 2)).norm(), 1e-12) << n;
    EXPECT_NEAR(m.inertia_about_com(2, 2), iz, 1e-9 * iz) << n;
    EXPECT_NEAR(m.inertia_about_com(0, 0), ix, 1e-9 * ix) << n;
    EXPECT_NEAR(m.inertia_about_com(1, 1), ix, 1e-9 * ix) << n;
    EXPECT_LT(std::abs(m.inertia_about_com(0, 1)), 1e-9 * iz) << n;
    // Against the cylinder: the polygon's area deficit is about (2 pi / n)^2 / 6.
    const double cyl_volume = kPi * r * r * h;
    const double polygon_error = std::pow(theta, 2) / 6;
    EXPECT_LT(std::abs(m.volume_m3 / cyl_volume - 1), 1.01 * polygon_error) << n;
    EXPECT_GT(std::abs(m.volume_m3 / cyl_volume - 1), 0.9 * polygon_error) << n;
    const double cyl_iz = rho * cyl_volume * r * r / 2;
    EXPECT_LT(std::abs(m.inertia_about_com(2, 2) / cyl_iz - 1), 2.1 * polygon_error) << n;
  }
}

TEST(Generator, BoxAndCylinderMassesMatchClosedForms) {
  for (const ObjectModel& o : default_set()) {
    const Vec3 size = o.bounds().sizes();
    double volume = 0;
    if (o.category == "box") {
      volume = size.prod();
    } else if (o.category == "cylinder") {
      // 32-gon with a flat face towards +x: the x extent is twice the apothem.
      const double r = size.x() / 2 / std::cos(kPi / 32);
      volume = 0.5 * 32 * r * r * std::sin(2 * kPi / 32) * size.z();
    } else {
      continue;
    }
    EXPECT_NEAR(o.mass.volume_m3, volume, 1e-6 * volume) << o.name;
    EXPECT_NEAR(o.mass.mass_kg, 150 * volume, 1e-6 * 150 * volume) << o.name;
    EXPECT_LT(o.mass.com.norm(), 1e-6) << o.name;
  }
}

// --- the generated set --------------------------------------------------------------------------

TEST(Generator, SetHasTheCategoriesCountsAndSplit) {
  const auto& set = default_set();
  ASSERT_EQ(set.size(), 200u);
  std::map<std::string, int> count, unseen;
  std::set<std::string> names;
  for (const auto& o : set) {
    ++count[o.category];
    unseen[o.category] += o.split == "unseen";
    EXPECT_TRUE(names.insert(o.name).second) << o.name;
  }
  for (const std::string& c : object_categories()) {
    EXPECT_EQ(count[c], 20) << c;
    EXPECT_EQ(unseen[c], 2) << c;
  }
  EXPECT_EQ(set[18].split, "unseen");
  EXPECT_EQ(set[17].split, "train");
  EXPECT_EQ(set[0].name, "mug_000");
}

TEST(Generator, EveryObjectHasSizeLabelsAndMassOfItsCategory) {
  for (const ObjectModel& o : default_set()) {
    const CategoryInfo& info = category_info(o.category);
    const Eigen::AlignedBox3d b = o.bounds();
    EXPECT_LT(b.center().norm(), 1e-6) << o.name << " is not centred on its bounding box";
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(b.sizes()[k], info.min_size_m[k] - 1e-6) << o.name << " axis " << k;
      EXPECT_LE(b.sizes()[k], info.max_size_m[k] + 1e-6) << o.name << " axis " << k;
    }
    const auto labels = o.part_labels();
    for (const std::string& label : info.required_labels)
      EXPECT_NE(std::find(labels.begin(), labels.end(), label), labels.end())
          << o.name << " lacks a '" << label << "' part";
    EXPECT_GT(o.mass.mass_kg, 0) << o.name;
    EXPECT_NEAR(o.mass.mass_kg, o.density_kg_m3 * o.mass.volume_m3, 1e-12) << o.name;
    EXPECT_GT(
        Eigen::SelfAdjointEigenSolver<Mat3>(o.mass.inertia_about_com).eigenvalues().minCoeff(), 0)
        << o.name;
    double parts_volume = 0;
    for (const auto& p : o.parts) parts_volume += mass_properties(p.hull, 1).volume_m3;
    EXPECT_NEAR(parts_volume, o.mass.volume_m3, 1e-12) << o.name;
  }
}

TEST(Generator, HandlesWhereTheHandoverClassifierNeedsThem) {
  for (const ObjectModel& o : default_set()) {
    if (o.category != "hammer" && o.category != "spatula" && o.category != "pan" &&
        o.category != "mug")
      continue;
    const auto centroid = o.part_centroid("handle");
    ASSERT_TRUE(centroid.has_value()) << o.name;
    EXPECT_TRUE(o.bounds().contains(*centroid)) << o.name;
    // The handle sits away from the middle of the object (a hammer's head, a pan's bowl).
    EXPECT_GT(centroid->norm(), 0.02) << o.name;
  }
}

TEST(Generator, MugsAndBowlsHaveARealCavity) {
  for (const ObjectModel& o : default_set()) {
    if (o.category != "mug" && o.category != "bowl" && o.category != "pan") continue;
    // The vessel's axis: the bottom's centroid in x, y; a point a third up is empty.
    const Vec3 bottom = *o.part_centroid("bottom");
    const Eigen::AlignedBox3d b = o.bounds();
    const Vec3 p(bottom.x(), bottom.y(), b.min().z() + 0.6 * b.sizes().z());
    EXPECT_FALSE(o.inside(p)) << o.name;
    EXPECT_TRUE(o.inside(bottom)) << o.name;
  }
}

TEST(Generator, PartsDoNotOverlap) {
  constexpr double kTolerance = 1e-6;  // m: float rounding of touching faces
  for (const ObjectModel& o : default_set()) {
    std::vector<Planes> planes;
    for (const auto& p : o.parts) planes.push_back(planes_of(p.hull));
    Rng rng(1, {std::hash<std::string>{}(o.name)});
    int overlapping = 0, tested = 0;
    for (std::size_t i = 0; i < o.parts.size(); ++i)
      for (const Vec3& p : sample_inside(o.parts[i].hull, planes[i], rng, 40)) {
        ++tested;
        for (std::size_t j = 0; j < o.parts.size(); ++j)
          if (j != i && planes[j].distance(p) < -kTolerance) ++overlapping;
      }
    EXPECT_GT(tested, int(30 * o.parts.size())) << o.name;
    EXPECT_EQ(overlapping, 0) << o.name;
  }
}

TEST(Generator, SurfaceShellsAgreeWithThePartsByContainment) {
  for (const ObjectModel& o : default_set()) {
    const TriangleMesh surface = o.surface();
    EXPECT_EQ(surface.open_edge_count(), 0u) << o.name;
    Eigen::AlignedBox3d box = o.bounds();
    box.extend(box.max() + 0.05 * box.sizes()).extend(box.min() - 0.05 * box.sizes());
    Rng rng(2, {std::hash<std::string>{}(o.name)});
    int disagree = 0, inside = 0;
    for (int i = 0; i < 300; ++i) {
      const Vec3 p(rng.uniform(box.min().x(), box.max().x()),
                   rng.uniform(box.min().y(), box.max().y()),
                   rng.uniform(box.min().z(), box.max().z()));
      const bool in_parts = o.inside(p);
      inside += in_parts;
      disagree += in_parts != contains(surface, p);
    }
    EXPECT_EQ(disagree, 0) << o.name;
    EXPECT_GT(inside, 0) << o.name;
  }
}

TEST(Generator, SameSeedSameObjectOtherSeedOtherObject) {
  const ObjectModel a = generate_object("mug", 3, 11), b = generate_object("mug", 3, 11);
  const ObjectModel c = generate_object("mug", 3, 12), d = generate_object("mug", 4, 11);
  EXPECT_EQ(a.geometry_hash(), b.geometry_hash());
  EXPECT_NE(a.geometry_hash(), c.geometry_hash());
  EXPECT_NE(a.geometry_hash(), d.geometry_hash());
  EXPECT_THROW_MESSAGE(generate_object("teapot", 0, 0), "unknown category 'teapot'", "known: ");
}

// --- object files -------------------------------------------------------------------------------

TEST(ObjectFiles, SameSeedGivesByteIdenticalFilesAnotherSeedDifferentOnes) {
  ObjectSetConfig config;
  config.instances_per_category = 3;
  config.unseen_per_category = 1;
  config.seed = 5;
  TempDir one, two, three;
  write_object_set(generate_object_set(config), one.path());
  write_object_set(generate_object_set(config), two.path());
  config.seed = 6;
  write_object_set(generate_object_set(config), three.path());
  ASSERT_EQ(file_count(one.path()), 61u);  // 30 objects x 2 files + index.json
  int differing = 0;
  for (const auto& entry : fs::directory_iterator(one.path())) {
    const std::string name = entry.path().filename().string();
    EXPECT_EQ(read_bytes(entry.path()), read_bytes(two / name)) << name;
    if (entry.path().extension() == ".obj")
      differing += read_bytes(entry.path()) != read_bytes(three / name);
  }
  EXPECT_EQ(differing, 30);
}

TEST(ObjectFiles, RoundTripKeepsEverything) {
  TempDir dir;
  std::vector<ObjectModel> objects;  // the first and last instance of each category
  for (const auto& o : default_set())
    if (o.name.ends_with("_000") || o.name.ends_with("_019")) objects.push_back(o);
  write_object_set(objects, dir.path());
  const std::vector<ObjectModel> back = read_object_set(dir.path());
  ASSERT_EQ(back.size(), objects.size());
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const ObjectModel &a = objects[i], &b = back[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.category, b.category);
    EXPECT_EQ(a.split, b.split);
    EXPECT_EQ(a.instance_seed, b.instance_seed);
    EXPECT_EQ(a.geometry_hash(), b.geometry_hash()) << a.name;
    ASSERT_EQ(a.parts.size(), b.parts.size());
    for (std::size_t k = 0; k < a.parts.size(); ++k) {
      EXPECT_EQ(a.parts[k].name, b.parts[k].name);
      EXPECT_EQ(a.parts[k].label, b.parts[k].label);
    }
    EXPECT_NEAR(a.mass.mass_kg, b.mass.mass_kg, 1e-12 * a.mass.mass_kg) << a.name;
  }
  EXPECT_EQ(load_object((dir / objects[0].name).string()).name, objects[0].name);
  EXPECT_EQ(load_object((dir / (objects[0].name + ".json")).string()).name, objects[0].name);
}

TEST(ObjectFiles, ASmallerSetReplacesALargerOneCleanly) {
  TempDir dir;
  ObjectSetConfig config;
  config.instances_per_category = 2;
  config.unseen_per_category = 1;
  config.categories = {"mug", "box"};
  write_object_set(generate_object_set(config), dir.path());
  EXPECT_EQ(file_count(dir.path()), 9u);
  config.categories = {"box"};
  write_object_set(generate_object_set(config), dir.path(), true);
  EXPECT_EQ(file_count(dir.path()), 5u);
  EXPECT_FALSE(fs::exists(dir / "mug_000.obj"));
  EXPECT_EQ(read_object_set(dir.path()).size(), 2u);
}

// The files of a folder, by name, with their contents.
std::map<std::string, std::string> folder_contents(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    out[e.path().filename().string()] = read_bytes(e.path());
  return out;
}

// Siblings of `dir` whose names start with its name and a dot (temporary or old folders).
std::vector<std::string> leftovers_beside(const fs::path& dir) {
  std::vector<std::string> out;
  const std::string prefix = dir.filename().string() + ".";
  for (const auto& e : fs::directory_iterator(dir.parent_path()))
    if (e.path().filename().string().starts_with(prefix))
      out.push_back(e.path().filename().string());
  return out;
}

// Two mugs and two boxes of seed `seed`.
std::vector<ObjectModel> small_set(std::uint64_t seed) {
  ObjectSetConfig config;
  config.instances_per_category = 2;
  config.unseen_per_category = 1;
  config.categories = {"mug", "box"};
  config.seed = seed;
  return generate_object_set(config);
}

TEST(ObjectSets, AnExistingSetIsReplacedOnlyWhenAskedAndThenWhole) {
  TempDir tmp;
  const fs::path dir = tmp / "objects";
  write_object_set(small_set(7), dir);
  const auto seven = folder_contents(dir);
  const std::vector<ObjectModel> eight = small_set(8);
  EXPECT_THROW_MESSAGE(write_object_set(eight, dir), "already holds an object set");
  EXPECT_EQ(folder_contents(dir), seven);
  // A set that fails half-way (an object without parts) leaves the old one as it was.
  std::vector<ObjectModel> broken = eight;
  broken[2].parts.clear();
  EXPECT_THROW_MESSAGE(write_object_set(broken, dir, true), broken[2].name, "has no parts");
  EXPECT_EQ(folder_contents(dir), seven);
  EXPECT_TRUE(leftovers_beside(dir).empty()) << leftovers_beside(dir)[0];
  // Into a new folder: nothing at all under the final name.
  EXPECT_THROW_MESSAGE(write_object_set(broken, tmp / "fresh"), broken[2].name, "has no parts");
  EXPECT_FALSE(fs::exists(tmp / "fresh"));
  EXPECT_TRUE(leftovers_beside(tmp / "fresh").empty());
  // Asked: the new set, whole, and nothing beside it.
  write_object_set(eight, dir, true);
  const std::vector<ObjectModel> back = read_object_set(dir);
  ASSERT_EQ(back.size(), eight.size());
  for (std::size_t i = 0; i < back.size(); ++i)
    EXPECT_EQ(back[i].geometry_hash(), eight[i].geometry_hash()) << back[i].name;
  EXPECT_TRUE(leftovers_beside(dir).empty()) << leftovers_beside(dir)[0];
  // A foreign folder is never replaced, --force or not.
  fs::create_directories(tmp / "mine");
  write_text(tmp / "mine" / "notes.txt", "mine");
  EXPECT_THROW_MESSAGE(write_object_set(eight, tmp / "mine", true), (tmp / "mine").string(),
                       "holds no object set (no index.json)", "refusing to write there");
  EXPECT_EQ(file_count(tmp / "mine"), 1u);
}

TEST(ObjectSets, ASetWhoseFilesDisagreeWithItsIndexIsRefused) {
  // What a replacement killed half-way used to leave: index.json of seed 7, some objects of seed 8.
  TempDir tmp;
  write_object_set(small_set(7), tmp / "seven");
  write_object_set(small_set(8), tmp / "eight");
  for (const char* ext : {".obj", ".json"})
    fs::copy_file(tmp / "eight" / ("box_001" + std::string(ext)),
                  tmp / "seven" / ("box_001" + std::string(ext)),
                  fs::copy_options::overwrite_existing);
  EXPECT_THROW_MESSAGE(read_object_set(tmp / "seven"), "index.json", "].instance_seed' is ",
                       "box_001.json");
  // So does one object of it read on its own (refine --object DIR/NAME).
  EXPECT_THROW_MESSAGE(load_object((tmp / "seven" / "box_001").string()), "].instance_seed' is ");
  EXPECT_EQ(load_object((tmp / "seven" / "box_000").string()).name, "box_000");
  // The command line says the same and labels nothing.
  std::string err;
  EXPECT_EQ(run_graspflow(fmt::format("label --objects {} -n 4 --shards {} -q",
                                      (tmp / "seven").string(), (tmp / "shards").string()),
                          &err),
            1);
  EXPECT_CONTAINS(err, "].instance_seed' is ");
  EXPECT_FALSE(fs::exists(tmp / "shards" / "shard-00000.h5"));
  // A category or split edited in one file only is refused too, naming the field.
  write_object_set(small_set(8), tmp / "edited");
  const std::vector<ObjectModel> edited = read_object_set(tmp / "edited");
  const std::string split = edited[0].split, other = split == "train" ? "unseen" : "train";
  std::string json = read_bytes(tmp / "edited" / "mug_000.json");
  const std::string from = "\"split\": \"" + split + "\"";
  ASSERT_CONTAINS(json, from);
  json.replace(json.find(from), from.size(), "\"split\": \"" + other + "\"");
  write_text(tmp / "edited" / "mug_000.json", json);
  EXPECT_THROW_MESSAGE(read_object_set(tmp / "edited"),
                       "field 'objects[0].split' is '" + split + "'");
}

TEST(ObjectFiles, MissingOrCorruptFilesAreClearErrors) {
  TempDir dir;
  write_object(default_set()[0], dir.path());  // mug_000
  const fs::path json = dir / "mug_000.json", obj = dir / "mug_000.obj";
  const std::string good_json = read_bytes(json), good_obj = read_bytes(obj);
  auto replace = [](std::string s, const std::string& from, const std::string& to) {
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };

  EXPECT_THROW_MESSAGE(read_object(dir / "nothing.json"), "nothing.json", "cannot open");
  write_text(json, "{ not json");
  EXPECT_THROW_MESSAGE(read_object(json), "mug_000.json", "not valid JSON");
  write_text(json, replace(good_json, "\"format_version\": 1", "\"format_version\": 7"));
  EXPECT_THROW_MESSAGE(read_object(json), "mug_000.json", "format_version");
  write_text(json, replace(good_json, "\"friction\": 1.0,", ""));
  EXPECT_THROW_MESSAGE(read_object(json), "mug_000.json", "'friction' is missing");
  write_text(json, replace(good_json, "\"name\": \"wall_3\"", "\"name\": \"wall_99\""));
  EXPECT_THROW_MESSAGE(read_object(json), "mug_000.obj", "no mesh named 'wall_99'");
  write_text(json, replace(good_json, "\"mass_kg\": 0.0", "\"mass_kg\": 0.5"));
  EXPECT_THROW_MESSAGE(read_object(json), "mug_000.json", "mass.mass_kg", "mug_000.obj");
  write_text(json, good_json);
  fs::remove(obj);
  EXPECT_THROW_MESSAGE(read_object(json), "mug_000.obj", "does not exist");
  write_text(obj, good_obj.substr(0, good_obj.size() / 2));  // truncated
  EXPECT_THROW_MESSAGE(read_object(json), "mug_000.obj");
  write_text(obj, good_obj);
  EXPECT_EQ(read_object(json).name, "mug_000");
}

TEST(Config, ObjectsYamlHoldsExactlyTheDefaults) {
  const auto loaded =
      load_config<ObjectSetConfig>(fs::path(GRASPFLOW_SOURCE_DIR) / "configs/objects.yaml");
  EXPECT_EQ(config_to_yaml(loaded), config_to_yaml(ObjectSetConfig{}));
  ObjectSetConfig bad;
  bad.categories = {"mug", "teapot"};
  EXPECT_THROW_MESSAGE(check_object_set_config(bad), "categories", "unknown category 'teapot'");
  bad.categories = {"mug", "mug"};
  EXPECT_THROW_MESSAGE(check_object_set_config(bad), "categories", "'mug' is listed twice");
  bad = {};
  bad.unseen_per_category = 21;
  EXPECT_THROW_MESSAGE(check_object_set_config(bad), "unseen_per_category", "21 exceeds",
                       fmt::format("instances_per_category ({})", bad.instances_per_category));
}

// --- mesh import --------------------------------------------------------------------------------

// Writes meshes with assimp's exporter. Text glTF needs a .bin beside it, which an in-memory
// export cannot name: that one goes through the binary glTF and Exporter::Export to a file.
void export_file(const std::vector<NamedMesh>& meshes, const fs::path& file,
                 const std::string& format) {
  if (format != "gltf2") {
    write_mesh_file(meshes, file, format);
    return;
  }
  const fs::path glb = file.parent_path() / "for_gltf.glb";
  write_mesh_file(meshes, glb, "glb2");
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(glb.string(), 0);
  ASSERT_NE(scene, nullptr);
  Assimp::Exporter exporter;
  ASSERT_EQ(exporter.Export(scene, "gltf2", file.string()), AI_SUCCESS)
      << exporter.GetErrorString();
  fs::remove(glb);
}

TEST(MeshImport, EveryFormatWrittenByAssimp) {
  TempDir dir;
  const TriangleMesh a = box_mesh({-0.05, -0.02, -0.01}, {0.0, 0.02, 0.03});
  const TriangleMesh b = box_mesh({0.0, -0.01, -0.01}, {0.04, 0.01, 0.01});
  const double va = mass_properties(a, 1).volume_m3, vb = mass_properties(b, 1).volume_m3;
  struct Case {
    std::string format, file;
    bool multi;  // the format keeps several meshes
  };
  const std::vector<Case> cases{{"objnomtl", "m.obj", true}, {"stl", "m.stl", false},
                                {"stlb", "mb.stl", false},   {"ply", "m.ply", false},
                                {"plyb", "mb.ply", false},   {"glb2", "m.glb", true},
                                {"gltf2", "m.gltf", true},   {"collada", "m.dae", true}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.format);
    const fs::path file = dir / c.file;
    if (c.multi) {
      export_file({{"big", a}, {"small", b}}, file, c.format);
      const ImportedObject imported = import_mesh(file, {});
      EXPECT_EQ(imported.report.method, "given");
      ASSERT_EQ(imported.object.parts.size(), 2u);
      EXPECT_NEAR(imported.object.mass.volume_m3, va + vb, 1e-6 * (va + vb));
      EXPECT_NEAR(imported.object.mass.mass_kg, 150 * (va + vb), 1e-6 * 150 * (va + vb));
      const Eigen::AlignedBox3d box = imported.object.bounds();
      EXPECT_LT((box.min() - Vec3(-0.05, -0.02, -0.01)).norm(), 1e-6);
      EXPECT_LT((box.max() - Vec3(0.04, 0.02, 0.03)).norm(), 1e-6);
    } else {
      export_file({{"big", a}}, file, c.format);
      MeshImportOptions options;
      options.scale = 2.0;
      const ImportedObject imported = import_mesh(file, options);
      EXPECT_EQ(imported.report.method, "convex");
      ASSERT_EQ(imported.object.parts.size(), 1u);
      EXPECT_NEAR(imported.object.mass.volume_m3, 8 * va, 1e-6 * 8 * va);
      EXPECT_NEAR(imported.report.volume_error, 0, 1e-9);
      EXPECT_TRUE(imported.object.mass_from_mesh);
    }
  }
}

TEST(MeshImport, ImportedObjectSurvivesTheObjectFiles) {
  TempDir dir;
  write_mesh_file(std::vector<NamedMesh>{{"l", l_shape()}}, dir / "ell.obj", "objnomtl");
  const ImportedObject imported = import_mesh(dir / "ell.obj", {});
  EXPECT_EQ(imported.object.name, "ell");
  fs::create_directory(dir / "out");
  write_object_set({imported.object}, dir / "out");
  const ObjectModel back = read_object(dir / "out" / "ell.json");
  EXPECT_TRUE(back.mass_from_mesh);
  EXPECT_NEAR(back.mass.volume_m3, 7e-6, 1e-12);
  EXPECT_EQ(back.geometry_hash(), imported.object.geometry_hash());
}

TEST(MeshImport, FilePrecisionRoundingIsStableUnderWritingAndReading) {
  // Measured cause of the irregular cup's hash mismatch: assimp's parser read some rounded
  // coordinates (~1e-4 m) back one float ulp away. A rounded value must survive the file.
  Rng rng(21, {});
  std::vector<Vec3> points;
  for (int i = 0; i < 3999; ++i) {  // 1333 triangles use them all
    const double magnitude = std::pow(10.0, rng.uniform(-8.5, 0.3));
    points.push_back(round_to_file_precision(
        Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)) * magnitude));
  }
  int unstable = 0;
  for (const Vec3& p : points) unstable += round_to_file_precision(p) != p;
  EXPECT_EQ(unstable, 0);
  // Through a real OBJ file: one triangle per three points, read back by value.
  TriangleMesh soup;
  soup.vertices = points;
  for (int i = 0; i + 2 < int(points.size()); i += 3) soup.triangles.emplace_back(i, i + 1, i + 2);
  TempDir dir;
  write_mesh_file(std::vector<NamedMesh>{{"soup", soup}}, dir / "soup.obj", "objnomtl");
  const std::vector<NamedMesh> back = read_mesh_file(dir / "soup.obj");
  ASSERT_EQ(back.size(), 1u);
  std::set<std::array<double, 3>> written, read;
  for (const Vec3& p : points) written.insert({p.x(), p.y(), p.z()});
  for (const Vec3& p : back[0].mesh.vertices) read.insert({p.x(), p.y(), p.z()});
  EXPECT_EQ(read, written);
}

TEST(MeshImport, IrregularThinCupSurvivesTheObjectFiles) {
  // 3 mm wall, jittered: its parts' hulls used to hash differently once written and read back.
  TempDir dir;
  for (std::uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE(seed);
    const TriangleMesh cup = irregular_cup(0.035, 0.003, 0.08, 0.003, 48, 0.0003, seed);
    ASSERT_EQ(cup.open_edge_count(), 0u);
    const fs::path mesh_file = dir / fmt::format("cup{}.obj", seed);
    write_mesh_file(std::vector<NamedMesh>{{"cup", cup}}, mesh_file, "objnomtl");
    const ImportedObject imported = import_mesh(mesh_file, {});
    EXPECT_EQ(imported.report.method, "decomposed");
    const fs::path out = dir / fmt::format("out{}", seed);
    write_object_set({imported.object}, out);
    const std::vector<ObjectModel> back = read_object_set(out);
    ASSERT_EQ(back.size(), 1u);
    EXPECT_EQ(back[0].geometry_hash(), imported.object.geometry_hash());
    ASSERT_EQ(back[0].parts.size(), imported.object.parts.size());
    for (std::size_t i = 0; i < back[0].parts.size(); ++i)
      EXPECT_EQ(back[0].parts[i].hull.vertices.size(),
                imported.object.parts[i].hull.vertices.size())
          << "part " << i;
  }
}

// The whole round trip as a user runs it: an irregular, non-convex mesh imported by
// `graspflow objects --mesh`, then every command that reads `--objects DIR`. (`graspflow bench`
// reads the set too but needs trained models: left to the benchmark's own tests.)
TEST(MeshImport, ImportedIrregularCupWorksWithEveryObjectsCommand) {
  TempDir dir;
  const TriangleMesh cup = irregular_cup(0.035, 0.003, 0.08, 0.003, 48, 0.0003, 7);
  const fs::path mesh_file = dir / "scan_cup.obj";
  write_mesh_file(std::vector<NamedMesh>{{"cup", cup}}, mesh_file, "objnomtl");
  const std::string objects = (dir / "objects").string();
  std::string err, out;
  ASSERT_EQ(run_graspflow(fmt::format("objects --mesh {} --out {}", mesh_file.string(), objects),
                          &err, &out),
            0)
      << err;
  EXPECT_CONTAINS(out, "method decomposed");
  EXPECT_CONTAINS(out, "max surface deviation");
  auto expect_runs = [&](const std::string& args, const fs::path& output) {
    SCOPED_TRACE(args);
    std::string e, o;
    EXPECT_EQ(run_graspflow(args, &e, &o), 0) << e;
    EXPECT_TRUE(fs::exists(output)) << output;
  };
  const fs::path shards = dir / "shards";
  expect_runs(fmt::format("label --objects {} --object scan_cup -n 24 --shards {} -q", objects,
                          shards.string()),
              shards / "manifest.json");
  expect_runs(fmt::format("export --acronym --shards {} --objects {} --out {}", shards.string(),
                          objects, (dir / "acronym").string()),
              dir / "acronym" / "scan_cup.h5");
  expect_runs(fmt::format("sample --sampler antipodal --objects {} --object scan_cup -n 16 "
                          "--out {} -q",
                          objects, (dir / "grasps.h5").string()),
              dir / "grasps.h5");
  expect_runs(fmt::format("observe --objects {} --object scan_cup --width 160 --height 120 "
                          "--points 256 --out {}",
                          objects, (dir / "cloud.h5").string()),
              dir / "cloud.h5");
  expect_runs(fmt::format("render --objects {} --object scan_cup --grasps {} --top 4 --cloud {} "
                          "--width 160 --height 120 --out {}",
                          objects, (dir / "grasps.h5").string(), (dir / "cloud.h5").string(),
                          (dir / "snap.png").string()),
              dir / "snap.png");
}

// Fraction of the sampled points of `empty` (inside the box, outside the solid by a margin) that
// the parts cover.
double covered_fraction(const std::vector<TriangleMesh>& parts,
                        const std::function<bool(const Vec3&)>& empty,
                        const Eigen::AlignedBox3d& box, int* samples) {
  std::vector<Planes> planes;
  for (const auto& p : parts) planes.push_back(planes_of(p));
  Rng rng(3, {});
  int n = 0, covered = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 p(rng.uniform(box.min().x(), box.max().x()),
                 rng.uniform(box.min().y(), box.max().y()),
                 rng.uniform(box.min().z(), box.max().z()));
    if (!empty(p)) continue;
    ++n;
    for (const auto& pl : planes)
      if (pl.distance(p) < -1e-9) {
        ++covered;
        break;
      }
  }
  *samples = n;
  return n ? double(covered) / n : 1.0;
}

void expect_parts_disjoint(const std::vector<TriangleMesh>& parts) {
  std::vector<Planes> planes;
  for (const auto& p : parts) planes.push_back(planes_of(p));
  Rng rng(4, {});
  for (std::size_t i = 0; i < parts.size(); ++i)
    for (const Vec3& p : sample_inside(parts[i], planes[i], rng, 50))
      for (std::size_t j = 0; j < parts.size(); ++j)
        if (j != i) {
          EXPECT_GE(planes[j].distance(p), -1e-7) << "parts " << i << " and " << j;
        }
}

TEST(Decomposition, LShapeSplitsIntoTwoExactParts) {
  const TriangleMesh mesh = l_shape();
  ASSERT_EQ(mesh.open_edge_count(), 0u);
  DecompositionReport report;
  const auto parts = decompose_convex(mesh, {}, &report);
  EXPECT_NEAR(report.mesh_volume_m3, 7e-6, 1e-15);
  EXPECT_EQ(parts.size(), 2u);  // one cut at the inner corner
  EXPECT_LT(report.volume_error, 1e-6);
  EXPECT_GE(report.volume_error, -1e-9);  // parts cover the solid
  expect_parts_disjoint(parts);
  // The notch (x > 1 cm, z > 1 cm) is empty space.
  int samples = 0;
  const double margin = 0.0005;
  const double fraction = covered_fraction(
      parts, [&](const Vec3& p) { return p.x() > 0.01 + margin && p.z() > 0.01 + margin; },
      mesh.bounds(), &samples);
  EXPECT_GT(samples, 1000);
  EXPECT_EQ(fraction, 0.0);
}

TEST(Decomposition, CupKeepsItsCavityEmpty) {
  const TriangleMesh mesh = cup_shape();
  ASSERT_EQ(mesh.open_edge_count(), 0u);
  DecompositionReport report;
  const auto parts = decompose_convex(mesh, {}, &report);
  std::printf("cup: %zu parts, volume error %.3f %%\n", parts.size(), 100 * report.volume_error);
  EXPECT_LT(report.volume_error, 0.01);
  EXPECT_GE(report.volume_error, -1e-9);
  EXPECT_GE(parts.size(), 5u);  // at least a bottom and four walls
  expect_parts_disjoint(parts);
  int samples = 0;
  const double margin = 0.001;
  const double fraction = covered_fraction(
      parts,
      [&](const Vec3& p) {
        return p.x() > 0.01 + margin && p.x() < 0.05 - margin && p.y() > 0.01 + margin &&
               p.y() < 0.05 - margin && p.z() > 0.01 + margin;
      },
      mesh.bounds(), &samples);
  EXPECT_GT(samples, 5000);
  EXPECT_LT(fraction, 0.005);
  // The solid is covered: points inside the mesh lie in some part.
  Rng rng(5, {});
  int inside = 0, missed = 0;
  std::vector<Planes> planes;
  for (const auto& p : parts) planes.push_back(planes_of(p));
  for (int i = 0; i < 3000; ++i) {
    const Vec3 p(rng.uniform(0, 0.06), rng.uniform(0, 0.06), rng.uniform(0, 0.05));
    if (!contains(mesh, p)) continue;
    ++inside;
    bool in_part = false;
    for (const auto& pl : planes) in_part = in_part || pl.distance(p) < 1e-9;
    missed += !in_part;
  }
  EXPECT_GT(inside, 1000);
  EXPECT_EQ(missed, 0);
}

TEST(Decomposition, RoundMugShellKeepsItsCavityEmpty) {
  const double r = 0.04, h = 0.1, wall = 0.005, bottom = 0.008;
  const TriangleMesh mesh = revolved_cup_mesh(r, h, wall, bottom, 32);
  ASSERT_EQ(mesh.open_edge_count(), 0u);
  DecompositionReport report;
  const auto parts = decompose_convex(mesh, {}, &report);
  std::printf("round mug shell (%zu triangles): %zu parts, volume error %.3f %%\n",
              mesh.triangles.size(), parts.size(), 100 * report.volume_error);
  // Axis-aligned cells cut a round wall into many pieces: 64 parts leave ~5.3 %, a layer of
  // about 0.3 mm on average over the inner wall (the cavity itself stays empty, below).
  EXPECT_LT(report.volume_error, 0.07);
  EXPECT_GE(report.volume_error, -1e-9);
  expect_parts_disjoint(parts);
  int samples = 0;
  const double margin = 0.002;
  const double fraction = covered_fraction(
      parts,
      [&](const Vec3& p) {
        return std::hypot(p.x(), p.y()) < r - wall - margin && p.z() > bottom + margin;
      },
      mesh.bounds(), &samples);
  std::printf("cavity points covered: %.3f %% of %d\n", 100 * fraction, samples);
  EXPECT_GT(samples, 5000);
  EXPECT_LT(fraction, 0.01);
}

TEST(Decomposition, ConvexBoxHasNoSurfaceDeviationAndTheJsonKeepsIt) {
  TempDir dir;
  write_mesh_file(
      std::vector<NamedMesh>{{"box", box_mesh({-0.03, -0.02, -0.05}, {0.03, 0.02, 0.05})}},
      dir / "box.obj", "objnomtl");
  const ImportedObject imported = import_mesh(dir / "box.obj", {});
  EXPECT_EQ(imported.report.method, "convex");
  EXPECT_LT(imported.report.max_surface_deviation_m, 1e-6);
  EXPECT_EQ(imported.report.deviation_samples, 20000u);  // one part: nothing shared
  ASSERT_TRUE(imported.object.approximation);
  write_object_set({imported.object}, dir / "out");
  const ObjectModel back = read_object(dir / "out" / "box.json");
  ASSERT_TRUE(back.approximation);
  EXPECT_EQ(back.approximation->method, "convex");
  EXPECT_EQ(back.approximation->max_surface_deviation_m, imported.report.max_surface_deviation_m);
  EXPECT_EQ(back.approximation->volume_error, imported.report.volume_error);
  EXPECT_EQ(back.approximation->deviation_samples, 20000u);
  // Files written before the field existed still read.
  std::string json = read_bytes(dir / "out" / "box.json");
  const std::size_t at = json.find("  \"decomposition\"");
  ASSERT_NE(at, std::string::npos);
  json.erase(at, json.find('}', at) + 3 - at);  // the block and its ",\n"
  write_text(dir / "out" / "box.json", json);
  const ObjectModel old = read_object(dir / "out" / "box.json");
  EXPECT_FALSE(old.approximation);
  EXPECT_EQ(old.geometry_hash(), imported.object.geometry_hash());
}

TEST(Decomposition, ThinCupStaysWithinTwoMillimetresAndKeepsItsCavityEmpty) {
  // A 3 mm wall, inner radius 3.5 cm, 8 cm tall, with a 3 mm bottom, jittered like a scan.
  TempDir dir;
  const double r_in = 0.035, wall = 0.003, h = 0.08, bottom = 0.003;
  const TriangleMesh cup = irregular_cup(r_in, wall, h, bottom, 48, 0.0003, 11);
  write_mesh_file(std::vector<NamedMesh>{{"cup", cup}}, dir / "cup.obj", "objnomtl");
  const auto start = std::chrono::steady_clock::now();
  const ImportedObject imported = import_mesh(dir / "cup.obj", {});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const DecompositionReport& r = imported.report;
  std::printf(
      "thin cup: %zu parts, volume error %.2f %%, max surface deviation %.3f mm "
      "(%zu samples), %.2f s\n",
      r.part_count, 100 * r.volume_error, 1000 * r.max_surface_deviation_m, r.deviation_samples,
      seconds);
  {
    // For comparison, the same decomposition without the deviation target (volume alone).
    DecompositionOptions volume_only;
    volume_only.target_surface_deviation_m = 1.0;
    DecompositionReport v;
    const auto t0 = std::chrono::steady_clock::now();
    decompose_convex(read_mesh_file(dir / "cup.obj")[0].mesh, volume_only, &v);
    std::printf(
        "  volume target alone: %zu parts, volume error %.2f %%, max surface deviation "
        "%.3f mm, %.2f s\n",
        v.part_count, 100 * v.volume_error, 1000 * v.max_surface_deviation_m,
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  EXPECT_EQ(r.method, "decomposed");
  EXPECT_LT(r.max_surface_deviation_m, 0.002);
  EXPECT_GT(r.deviation_samples, 5000u);  // of 20000: faces shared between parts are skipped
  EXPECT_GE(r.volume_error, -1e-6);
  // The cavity: on the axis from just above the bottom to just below the rim, and a ring 5 mm
  // inside the wall at mid height, outside every part.
  const ObjectModel& object = imported.object;
  EXPECT_FALSE(object.inside(Vec3(0, 0, h / 2)));
  for (double z = bottom + 0.005; z < h - 0.005; z += 0.005)
    EXPECT_FALSE(object.inside(Vec3(0, 0, z))) << "z " << z;
  for (int k = 0; k < 16; ++k) {
    const double a = 2 * kPi * k / 16;
    EXPECT_FALSE(
        object.inside(Vec3((r_in - 0.005) * std::cos(a), (r_in - 0.005) * std::sin(a), h / 2)))
        << "angle " << a;
  }
}

// --- bad input ----------------------------------------------------------------------------------

// Runs `graspflow objects ... --out DIR/out` and checks the failure: status 1, every expected
// piece in the message, and no output folder content.
void expect_cli_failure(const TempDir& dir, const std::string& args,
                        std::initializer_list<std::string> message) {
  std::string err;
  const fs::path out = dir / "out";
  const int status = run_cli(fmt::format("objects {} --out {}", args, out.string()), &err);
  EXPECT_EQ(status, 1) << args << ": " << err;
  for (const auto& m : message) EXPECT_CONTAINS(err, m) << args;
  EXPECT_EQ(file_count(out), 0u) << args;
  fs::remove_all(out);
}

TEST(BadInput, EachMeshProblemIsOneClearMessageAndNoOutput) {
  TempDir dir;
  const TriangleMesh cube = box_mesh({0, 0, 0}, {0.1, 0.1, 0.1});

  expect_cli_failure(dir, "--mesh " + (dir / "missing.obj").string(),
                     {"missing.obj", "does not exist"});

  write_text(dir / "garbage.stl", "this is not a mesh at all");
  expect_cli_failure(dir, "--mesh " + (dir / "garbage.stl").string(),
                     {"garbage.stl", "cannot read mesh"});

  write_text(dir / "empty.obj", "# nothing\nv 0 0 0\nv 1 0 0\n");
  expect_cli_failure(dir, "--mesh " + (dir / "empty.obj").string(), {"empty.obj", "no triangles"});
  write_text(dir / "empty.stl", "solid x\nendsolid x\n");
  expect_cli_failure(dir, "--mesh " + (dir / "empty.stl").string(), {"empty.stl", "cannot read"});

  // Assimp's exporter mangles NaN (it indexes vertices by value): written by hand.
  write_text(dir / "nan.obj",
             "v 0 0 0\nv 0.1 0 0\nv 0 nan 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  expect_cli_failure(dir, "--mesh " + (dir / "nan.obj").string(), {"nan.obj", "NaN or infinite"});

  TriangleMesh inf_mesh = cube;
  inf_mesh.vertices[0].y() = std::numeric_limits<double>::infinity();
  write_mesh_file(std::vector<NamedMesh>{{"inf", inf_mesh}}, dir / "inf.ply", "ply");
  expect_cli_failure(dir, "--mesh " + (dir / "inf.ply").string(), {"inf.ply", "NaN or infinite"});

  // A tetrahedron squashed flat: closed, but encloses nothing.
  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}, {0.1, 0.1, 0}};
  flat.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  write_mesh_file(std::vector<NamedMesh>{{"flat", flat}}, dir / "flat.obj", "objnomtl");
  expect_cli_failure(dir, "--mesh " + (dir / "flat.obj").string(), {"flat.obj", "zero volume"});

  TriangleMesh open = cube;
  open.triangles.pop_back();
  open.triangles.pop_back();
  write_mesh_file(std::vector<NamedMesh>{{"open", open}}, dir / "open.stl", "stl");
  expect_cli_failure(dir, "--mesh " + (dir / "open.stl").string() + " --no-repair",
                     {"open.stl", "not watertight", "1 hole(s) (4 edges with one triangle)"});
  // Three faces gone: half the surface is a shape, not a hole; the repair refuses it.
  TriangleMesh half_open = cube;
  half_open.triangles.resize(6);
  write_mesh_file(std::vector<NamedMesh>{{"half_open", half_open}}, dir / "half_open.stl", "stl");
  expect_cli_failure(dir, "--mesh " + (dir / "half_open.stl").string(),
                     {"half_open.stl", "not watertight", "repair: filled 1 hole(s)",
                      "over the limit of 20 % of the area"});
  // Two triangles of the cube flipped: closed, but not consistently oriented.
  TriangleMesh flipped = cube;
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
  write_mesh_file(std::vector<NamedMesh>{{"flipped", flipped}}, dir / "flipped.obj", "objnomtl");
  expect_cli_failure(dir, "--mesh " + (dir / "flipped.obj").string() + " --no-repair",
                     {"flipped.obj", "mesh 'flipped' is not watertight", "opposite orientation"});

  write_mesh_file(std::vector<NamedMesh>{{"cube", cube}}, dir / "cube.obj", "objnomtl");
  expect_cli_failure(dir, "--mesh " + (dir / "cube.obj").string() + " --scale 100",
                     {"cube.obj", "larger than 2 m"});
  expect_cli_failure(dir, "--mesh " + (dir / "cube.obj").string() + " --scale 0.01",
                     {"cube.obj", "smaller than 0.005 m"});
  expect_cli_failure(dir, "--mesh " + (dir / "cube.obj").string() + " --scale -1",
                     {"cube.obj", "scale"});
  // So small that every corner rounds to the same point: the scale is named, not "no triangles".
  expect_cli_failure(dir, "--mesh " + (dir / "cube.obj").string() + " --scale 1e-9",
                     {"cube.obj", "after scaling by 1e-09", "wrong scale or units"});

  expect_cli_failure(dir, "--config " + (dir / "none.yaml").string(), {"none.yaml", "cannot open"});
  write_text(dir / "broken.yaml", "seed: 3\ninstances_per_category: [\n");
  expect_cli_failure(dir, "--config " + (dir / "broken.yaml").string(), {"broken.yaml"});
  write_text(dir / "unknown.yaml", "seed: 3\ncolour: red\n");
  expect_cli_failure(dir, "--config " + (dir / "unknown.yaml").string(),
                     {"unknown.yaml:2", "colour"});
  write_text(dir / "teapot.yaml", "categories: [mug, teapot]\n");
  expect_cli_failure(dir, "--config " + (dir / "teapot.yaml").string(), {"teapot"});

  // The good mesh goes through, with its report.
  std::string err;
  EXPECT_EQ(run_cli(fmt::format("objects --mesh {} --out {}", (dir / "cube.obj").string(),
                                (dir / "good").string()),
                    &err),
            0)
      << err;
  EXPECT_EQ(file_count(dir / "good"), 3u);
}

TEST(BadInput, ReplacingASetNeedsForce) {
  TempDir dir;
  write_text(dir / "objects.yaml",
             "seed: 7\ninstances_per_category: 1\nunseen_per_category: 0\ncategories: [box]\n");
  const std::string objects = (dir / "set").string();
  const std::string args =
      fmt::format("objects --config {} --out {}", (dir / "objects.yaml").string(), objects);
  std::string err;
  ASSERT_EQ(run_cli(args, &err), 0) << err;
  const std::string index = read_bytes(dir / "set" / "index.json");
  EXPECT_EQ(run_cli(args + " --seed 8", &err), 1);
  EXPECT_CONTAINS(err, "already holds an object set");
  EXPECT_CONTAINS(err, "--force");
  EXPECT_EQ(read_bytes(dir / "set" / "index.json"), index);
  ASSERT_EQ(run_cli(args + " --seed 8 --force", &err), 0) << err;
  EXPECT_NE(read_bytes(dir / "set" / "index.json"), index);
  EXPECT_EQ(file_count(dir / "set"), 3u);
  EXPECT_EQ(file_count(dir.path()), 2u);  // objects.yaml and set: nothing beside it
}

TEST(BadInput, RefusesAForeignNonEmptyFolder) {
  TempDir dir;
  write_text(dir / "notes.txt", "mine");
  std::string err;
  EXPECT_EQ(run_cli(fmt::format("objects --out {}", dir.path().string()), &err), 1);
  EXPECT_CONTAINS(err, "refusing");
  EXPECT_EQ(file_count(dir.path()), 1u);
}

}  // namespace
}  // namespace graspflow::objects
