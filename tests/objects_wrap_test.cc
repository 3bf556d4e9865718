// The alpha wrap (repair: wrap, issue 27): raw meshes (open, self-intersecting, loose triangles,
// assimp-testmodels' failing files) become closed surfaces within the offset plus alpha of the
// input both ways, checked against distances measured here, not only the wrap's own report; the
// `repair` field's old values still load and dump as before; an open sheet is never solidified
// without a word.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "graspflow/core/config.h"
#include "graspflow/core/rng.h"
#include "graspflow/objects/mesh_collection.h"
#include "graspflow/objects/mesh_import.h"
#include "graspflow/objects/object_generator.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/surface_distance.h"
#include "test_support.h"

namespace graspflow::objects {
namespace {

namespace fs = std::filesystem;
using graspflow::testing::run_graspflow;
using graspflow::testing::TempDir;
constexpr double kPi = std::numbers::pi;
const fs::path kAssimpModels = "/usr/share/assimp/models";  // Debian's assimp-testmodels

TriangleMesh box_mesh(const Vec3& lo, const Vec3& hi) {
  std::vector<Vec3> corners;
  for (int i = 0; i < 8; ++i)
    corners.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  return convex_hull(corners);
}

// An open cup of zero thickness: a disc of radius r at z = 0 and a wall up to z = h, n sides.
TriangleMesh open_cup(double r, double h, int n) {
  TriangleMesh mesh;
  mesh.vertices.emplace_back(0, 0, 0);
  for (int k = 0; k < n; ++k)
    for (double z : {0.0, h})
      mesh.vertices.emplace_back(r * std::cos(2 * kPi * k / n), r * std::sin(2 * kPi * k / n), z);
  auto bottom = [&](int k) { return 1 + 2 * (k % n); };
  auto top = [&](int k) { return 2 + 2 * (k % n); };
  for (int k = 0; k < n; ++k) {
    mesh.triangles.emplace_back(0, bottom(k + 1), bottom(k));
    mesh.triangles.emplace_back(bottom(k), bottom(k + 1), top(k + 1));
    mesh.triangles.emplace_back(bottom(k), top(k + 1), top(k));
  }
  return mesh;
}

// An open cone of 10 triangles (radius r, apex at height h): a sheet with one boundary loop.
TriangleMesh cone_sheet(double r, double h) {
  TriangleMesh mesh;
  mesh.vertices.emplace_back(0, 0, h);
  for (int k = 0; k < 10; ++k)
    mesh.vertices.emplace_back(r * std::cos(2 * kPi * k / 10), r * std::sin(2 * kPi * k / 10), 0);
  for (int k = 0; k < 10; ++k) mesh.triangles.emplace_back(0, 1 + k, 1 + (k + 1) % 10);
  return mesh;
}

// The wrap against `input` measured here: the largest distance each way over n samples.
struct Measured {
  double wrap_to_input = 0, input_to_wrap = 0;
};
Measured measure(const TriangleMesh& wrap, const TriangleMesh& input, std::size_t n) {
  Measured m;
  Rng rng(7, {1});
  const SurfaceDistance to_input(input), to_wrap(wrap);
  for (const auto& s : sample_surface(wrap, n, rng))
    m.wrap_to_input = std::max(m.wrap_to_input, to_input.distance(s.point));
  for (const auto& s : sample_surface(input, n, rng))
    m.input_to_wrap = std::max(m.input_to_wrap, to_wrap.distance(s.point));
  return m;
}

// Wraps `input` with the defaults and checks what holds for any input: closed, outward, within
// offset + alpha of the input (a wrap triangle's circumradius is at most about alpha and its
// corners lie on the offset surface), the report agreeing with distances measured here. When
// `all_reachable`, every point of the input is on its outer surface, so it too lies within
// offset + alpha of the wrap.
WrapReport expect_wrap(const TriangleMesh& input, const std::string& what, bool all_reachable,
                       TriangleMesh* out = nullptr) {
  const WrapOptions options;
  const double bound = options.offset_m + options.alpha_m;
  TriangleMesh wrap = input;
  const WrapReport report = wrap_mesh(wrap, options, 20000);
  EXPECT_TRUE(report.wrapped) << what;
  EXPECT_EQ(wrap.open_edge_count(), 0u) << what;
  EXPECT_GT(mass_properties(wrap, 1.0).volume_m3, 0) << what << ": not outward";
  EXPECT_EQ(report.wrap_triangles, wrap.triangles.size()) << what;
  const Measured m = measure(wrap, input, 20000);
  EXPECT_LE(m.wrap_to_input, bound) << what;
  EXPECT_LE(report.wrap_to_input_max_m, bound) << what;
  // The wrap keeps its distance: its mean is about the offset (not on the input, not far off).
  EXPECT_NEAR(report.wrap_to_input_mean_m, options.offset_m, 0.5 * options.offset_m) << what;
  // Two estimates of one maximum on different samples (a sampled maximum is noisy where the
  // wrap has sharp rims): within a quarter of each other.
  EXPECT_NEAR(report.wrap_to_input_max_m, m.wrap_to_input, 0.25 * m.wrap_to_input) << what;
  EXPECT_NEAR(report.input_to_wrap_max_m, m.input_to_wrap, 0.25 * m.input_to_wrap) << what;
  if (all_reachable) {
    EXPECT_LE(m.input_to_wrap, bound) << what;
    EXPECT_LT(report.buried_area_fraction, 1e-3) << what;
  }
  std::printf(
      "%s: %zu -> %zu triangles, wrap->input %.3f mm (mean %.3f), input->wrap %.3f mm, "
      "buried %.2f %%, %.2f s\n",
      what.c_str(), report.input_triangles, report.wrap_triangles, 1e3 * report.wrap_to_input_max_m,
      1e3 * report.wrap_to_input_mean_m, 1e3 * report.input_to_wrap_max_m,
      100 * report.buried_area_fraction, report.seconds);
  if (out) *out = std::move(wrap);
  return report;
}

TEST(MeshWrap, AnOpenCupBecomesAThinClosedShellNotASolid) {
  const double r = 0.04, h = 0.08;
  const TriangleMesh cup = open_cup(r, h, 48);
  ASSERT_GT(cup.open_edge_count(), 0u);
  const WrapReport report = expect_wrap(cup, "open cup", true);
  // A shell 2 x offset thick over the cup's area (the rim adds a little), never the filled cup.
  const double shell = cup.area() * 2 * report.offset_m;
  EXPECT_GT(report.wrap_volume_m3, 0.8 * shell);
  EXPECT_LT(report.wrap_volume_m3, 1.3 * shell);
  EXPECT_TRUE(std::isnan(report.input_volume_m3));  // an open surface has none
  EXPECT_TRUE(std::isnan(report.volume_change));
}

TEST(MeshWrap, ASelfIntersectingUnionOfTwoBoxesWrapsItsOuterSurface) {
  // A plus sign (cm): A = [-3,3] x [-1,1] x [-1,1], B = [-1,1] x [-3,3] x [-1,1], one soup.
  TriangleMesh soup = box_mesh({-0.03, -0.01, -0.01}, {0.03, 0.01, 0.01});
  soup.append(box_mesh({-0.01, -0.03, -0.01}, {0.01, 0.03, 0.01}));
  const WrapReport report = expect_wrap(soup, "two boxes", false);
  const WrapOptions o;
  // Each box's faces inside the other (four 2 x 2 cm squares) lie min(1 - |u|, 1 - |z|) cm deep
  // in the union: 1 cm at their centres, so the input lies up to 1 cm + offset from the wrap...
  EXPECT_GT(report.input_to_wrap_max_m, 0.009);
  EXPECT_LT(report.input_to_wrap_max_m, 0.01 + o.offset_m + o.alpha_m);
  // ... and what is deeper than alpha (the wrap adds the offset, the threshold is offset +
  // alpha) is buried: 4 (2 - 2 alpha)^2 of the soup's 112 cm^2.
  const double a = o.alpha_m * 100;  // cm
  EXPECT_NEAR(report.buried_area_fraction, 4 * (2 - 2 * a) * (2 - 2 * a) / 112, 0.01);
  // The soup's volume counts the overlap twice (48 cm^3); the union is 40 cm^3, the wrap that
  // plus about its 88 cm^2 of outer surface times the offset.
  EXPECT_NEAR(report.input_volume_m3, 48e-6, 1e-9);
  const double outer = 88e-4 * o.offset_m;
  EXPECT_GT(report.wrap_volume_m3, 40e-6 + 0.5 * outer);
  EXPECT_LT(report.wrap_volume_m3, 40e-6 + 1.5 * outer);
  EXPECT_NEAR(report.volume_change, report.wrap_volume_m3 / 48e-6 - 1, 1e-12);
}

TEST(MeshWrap, LooseTrianglesOfABoxCloseIntoTheBox) {
  // A 4 cm cube's 12 triangles, none sharing a vertex, each shrunk 0.3 mm towards its centre
  // (gaps far under 2 alpha) and every other one flipped.
  const TriangleMesh cube = box_mesh({0, 0, 0}, {0.04, 0.04, 0.04});
  TriangleMesh loose;
  for (std::size_t t = 0; t < cube.triangles.size(); ++t) {
    Vec3 c = Vec3::Zero();
    for (int k = 0; k < 3; ++k) c += cube.vertices[cube.triangles[t][k]] / 3;
    const int n = int(loose.vertices.size());
    for (int k = 0; k < 3; ++k) {
      const Vec3 v = cube.vertices[cube.triangles[t][k]];
      loose.vertices.push_back(v + 0.0003 * (c - v).normalized());
    }
    loose.triangles.emplace_back(n, t % 2 ? n + 2 : n + 1, t % 2 ? n + 1 : n + 2);
  }
  ASSERT_GT(loose.open_edge_count(), 0u);
  const WrapReport report = expect_wrap(loose, "loose triangles", true);
  const WrapOptions o;
  const double cube_volume = 0.04 * 0.04 * 0.04, offset_shell = cube.area() * o.offset_m;
  EXPECT_GT(report.wrap_volume_m3, cube_volume);
  EXPECT_LT(report.wrap_volume_m3, cube_volume + 1.5 * offset_shell);
}

TEST(MeshWrap, AssimpTestModelsThatFailStrictImportWrapClosed) {
  ASSERT_TRUE(fs::exists(kAssimpModels / "STL/triangle.stl"))
      << "assimp-testmodels is not installed (tools/install-deps)";
  // Files the strict import refuses (docs/mesh-import.md): a lone triangle and a flat polygon
  // (not closed), Wuson with 54 holes and a spider in 19 open pieces at the workflow's scales.
  struct Case {
    const char* file;
    double scale;
    bool reachable;  // no interior geometry: every input point on the outer surface
  };
  for (const Case& c :
       {Case{"STL/triangle.stl", 0.001, true}, Case{"OBJ/concave_polygon.obj", 0.01, true},
        Case{"OBJ/WusonOBJ.obj", 0.03, false}, Case{"OBJ/spider.obj", 0.0005, false}}) {
    MeshImportOptions strict;
    strict.scale = c.scale;
    strict.min_size_m = 1e-6;
    EXPECT_THROW(import_mesh(kAssimpModels / c.file,
                             [&] {
                               MeshImportOptions off = strict;
                               off.repair = RepairMode::kOff;
                               return off;
                             }()),
                 MeshImportError)
        << c.file << " imports strictly: not a failing file";
    std::vector<NamedMesh> meshes = read_mesh_file(kAssimpModels / c.file, c.scale);
    TriangleMesh input;
    for (const auto& m : meshes) input.append(m.mesh);
    expect_wrap(input, c.file, c.reachable);
  }
}

TEST(MeshWrap, AnOpenSheetIsNeverSilentlySolidified) {
  TempDir dir;
  const double r = 0.01, h = 0.05;
  write_mesh_file(std::vector<NamedMesh>{{"cone", cone_sheet(r, h)}}, dir / "cone.obj", "objnomtl");
  MeshImportOptions options;
  // Off: refused as not closed, naming the way past it.
  options.repair = RepairMode::kOff;
  try {
    import_mesh(dir / "cone.obj", options);
    ADD_FAILURE() << "an open cone imported with repair off";
  } catch (const MeshImportError& e) {
    EXPECT_EQ(e.failure(), MeshFailure::kNotClosed);
    EXPECT_CONTAINS(e.what(), "--repair wrap");
  }
  // Close: its base is filled, and the import says how far that lies from the given surface:
  // the base's centre is r h / sqrt(r^2 + h^2) from the cone (the parts' deviation shows it).
  options.repair = RepairMode::kClose;
  const ImportedObject closed = import_mesh(dir / "cone.obj", options);
  const double base_centre = r * h / std::hypot(r, h);
  EXPECT_TRUE(closed.repair.attempted && closed.repair.filled_holes == 1);
  EXPECT_NEAR(closed.repair.filled_max_distance_m, base_centre, 0.1 * base_centre);
  EXPECT_NEAR(closed.report.max_surface_deviation_m, base_centre, 0.1 * base_centre);
  EXPECT_CONTAINS(closed.repair.summary(), "mm from the given surface");
  // Wrap: a thin shell, not the solid cone.
  options.repair = RepairMode::kWrap;
  const ImportedObject wrapped = import_mesh(dir / "cone.obj", options);
  ASSERT_TRUE(wrapped.wrap.wrapped);
  const double solid = kPi * r * r * h / 3;
  EXPECT_LT(wrapped.object.mass.volume_m3, 0.2 * solid);
  EXPECT_LE(wrapped.wrap.input_to_wrap_max_m,
            options.wrap_options.offset_m + options.wrap_options.alpha_m);
}

TEST(MeshWrap, RepairFieldReadsOldAndNewValuesAndDumpsOldOnesAsBefore) {
  auto load = [](const std::string& text) {
    MeshImportOptions o;
    load_config_text(text, "import.yaml", o);
    return o;
  };
  EXPECT_EQ(load("repair: true").repair, RepairMode::kClose);
  EXPECT_EQ(load("repair: false").repair, RepairMode::kOff);
  EXPECT_EQ(load("repair: close").repair, RepairMode::kClose);
  EXPECT_EQ(load("repair: off").repair, RepairMode::kOff);
  const MeshImportOptions wrap =
      load("repair: wrap\nwrap_options: {alpha_m: 0.003, offset_m: 1e-4}");
  EXPECT_EQ(wrap.repair, RepairMode::kWrap);
  EXPECT_EQ(wrap.wrap_options.alpha_m, 0.003);
  EXPECT_THROW_MESSAGE(load("\nrepair: maybe"), "import.yaml:2", "repair", "'maybe' is not one of");
  EXPECT_THROW_MESSAGE(load("wrap_options: {alpha_m: 0}"), "wrap_options.alpha_m");
  // The defaults dump as they did before wrap existed (stored configs compare equal)...
  const std::string dump = config_to_yaml(MeshImportOptions{});
  EXPECT_CONTAINS(dump, "\nrepair: true\n");
  EXPECT_NOT_CONTAINS(dump, "wrap_options");
  EXPECT_CONTAINS(config_to_yaml(load("repair: false")), "\nrepair: false\n");
  // configs/objects.yaml holds the wrap defaults too (its dump leaves them out when not wrap).
  const auto set =
      load_config<ObjectSetConfig>(fs::path(GRASPFLOW_SOURCE_DIR) / "configs/objects.yaml");
  EXPECT_EQ(set.import.wrap_options.alpha_m, WrapOptions{}.alpha_m);
  EXPECT_EQ(set.import.wrap_options.offset_m, WrapOptions{}.offset_m);
  EXPECT_EQ(set.import.repair, RepairMode::kClose);
  // ... and a wrap config reads back as itself.
  const MeshImportOptions again = load(config_to_yaml(wrap));
  EXPECT_EQ(again.repair, RepairMode::kWrap);
  EXPECT_EQ(again.wrap_options.offset_m, 1e-4);
}

TEST(MeshWrap, CollectionReportHasWrapFiguresAndRemedies) {
  TempDir dir;
  fs::create_directories(dir / "meshes");
  write_mesh_file(std::vector<NamedMesh>{{"cone", cone_sheet(0.01, 0.05)}}, dir / "meshes/cone.obj",
                  "objnomtl");
  write_mesh_file(std::vector<NamedMesh>{{"huge", box_mesh({0, 0, 0}, {30, 30, 30})}},
                  dir / "meshes/huge.obj", "objnomtl");
  std::string err, out;
  // Strict: the cone fails, naming --repair wrap; the huge box names a scale.
  ASSERT_EQ(run_graspflow(fmt::format("objects --meshes {} --out {} -q --repair off",
                                      (dir / "meshes").string(), (dir / "strict").string()),
                          &err, &out),
            1)
      << err;
  EXPECT_CONTAINS(out, "not_closed");
  EXPECT_CONTAINS(out, "(try --repair wrap");
  EXPECT_CONTAINS(out, "(try a scale");
  const std::string strict = graspflow::testing::read_bytes(dir / "strict/import_report.json");
  EXPECT_CONTAINS(strict, "\"remedy\": \"--repair wrap");
  // Wrap: the cone imports with its deviation figures in the report.
  ASSERT_EQ(run_graspflow(fmt::format("objects --meshes {} --out {} -q --repair wrap",
                                      (dir / "meshes").string(), (dir / "wrap").string()),
                          &err, &out),
            0)
      << err;
  const std::string wrapped = graspflow::testing::read_bytes(dir / "wrap/import_report.json");
  EXPECT_CONTAINS(wrapped, "\"wrap_to_input_max_m\"");
  EXPECT_CONTAINS(wrapped, "\"buried_area_fraction\"");
  EXPECT_CONTAINS(wrapped, "repair: wrap");  // the import config
  // --no-repair stays an alias of off, and the two do not combine.
  EXPECT_NE(run_graspflow(fmt::format("objects --meshes {} --out {} -q --no-repair --repair wrap",
                                      (dir / "meshes").string(), (dir / "x").string()),
                          &err),
            0);
}

TEST(MeshWrap, AWrapOverItsLimitsNamesTheScale) {
  // assimp-testmodels' triangle.stl at scale 1 is a 2 m triangle: at alpha 1.5 mm its wrap runs
  // out of memory after 1.5 minutes; under a 1 s timeout it times out, and the remedy names
  // the scale and alpha, not only the limit.
  const fs::path file = kAssimpModels / "STL/triangle.stl";
  ASSERT_TRUE(fs::exists(file)) << "no assimp-testmodels: tools/install-deps installs it";
  TempDir dir;
  fs::create_directories(dir / "meshes");
  fs::copy_file(file, dir / "meshes/triangle.stl");
  std::string err, out;
  ASSERT_EQ(run_graspflow(fmt::format("objects --meshes {} --out {} -q -j 1 --repair wrap "
                                      "--timeout 1",
                                      (dir / "meshes").string(), (dir / "wrap").string()),
                          &err, &out),
            1)
      << err;
  EXPECT_CONTAINS(out, "timeout");
  EXPECT_CONTAINS(out, "(try --timeout above 1 s (wrapped: first check the scale");
  const std::string report = graspflow::testing::read_bytes(dir / "wrap/import_report.json");
  EXPECT_CONTAINS(report, "import.wrap_options.alpha_m");
}

}  // namespace
}  // namespace graspflow::objects
