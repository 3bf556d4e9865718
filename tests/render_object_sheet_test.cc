// The object contact sheet (render/object_sheet.h, `graspflow objects --sheet`): a source mesh,
// open or in pieces, drawn where its parts are; one panel per imported mesh through the tool.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "graspflow/objects/mesh_import.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/render/object_sheet.h"
#include "test_support.h"

namespace graspflow::render {
namespace {

namespace fs = std::filesystem;
using graspflow::testing::TempDir;

// Pixels of the w x h window at (x0, y0) that differ from the renderer's grey background, the
// top `skip_rows` (the caption) left out.
std::vector<bool> foreground(const Image& image, int x0, int y0, int w, int h, int skip_rows) {
  std::vector<bool> mask(std::size_t(w) * h, false);
  const int bg = static_cast<int>(std::lround(0.82 * 255));
  for (int v = skip_rows; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const std::uint8_t* p = image.pixel(x0 + u, y0 + v);
      mask[std::size_t(v) * w + u] =
          std::abs(p[0] - bg) + std::abs(p[1] - bg) + std::abs(p[2] - bg) > 12;
    }
  return mask;
}

std::size_t count(const std::vector<bool>& mask) {
  return static_cast<std::size_t>(std::count(mask.begin(), mask.end(), true));
}

// Intersection over union of two masks of the same size.
double overlap(const std::vector<bool>& a, const std::vector<bool>& b) {
  std::size_t both = 0, either = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    both += a[i] && b[i];
    either += a[i] || b[i];
  }
  return either ? static_cast<double>(both) / static_cast<double>(either) : 0;
}

// The source half and the parts half of panel i of a sheet: their silhouettes' overlap.
double halves_overlap(const Image& sheet, const ObjectSheetOptions& o, int i) {
  const int x0 = (i % o.columns) * 2 * o.frame_width, y0 = (i / o.columns) * o.frame_height;
  const int caption = o.frame_height / 4;
  return overlap(foreground(sheet, x0, y0, o.frame_width, o.frame_height, caption),
                 foreground(sheet, x0 + o.frame_width, y0, o.frame_width, o.frame_height, caption));
}

TEST(ObjectSheet, AnOpenSourceInPiecesIsDrawnWhereItsPartsAre) {
  // A 6 x 4 x 3 cm box away from the origin and turned; its source: the same box without its
  // top, as two loose pieces (the bottom and the four sides), each open.
  objects::ObjectModel box = objects::make_box_object("box", Vec3(0.06, 0.04, 0.03));
  const Pose X = Pose(Eigen::Translation3d(0.05, -0.03, 0.02) *
                      Eigen::AngleAxisd(0.6, Vec3(1, 2, 3).normalized()));
  objects::TriangleMesh bottom, sides;
  const objects::TriangleMesh& hull = box.parts.at(0).hull;
  for (std::size_t t = 0; t < hull.triangles.size(); ++t) {
    const double nz = objects::triangle_normal(hull, static_cast<int>(t)).z();
    if (nz > 0.5) continue;  // the top is missing
    objects::TriangleMesh& piece = nz < -0.5 ? bottom : sides;
    const int base = static_cast<int>(piece.vertices.size());
    for (int k = 0; k < 3; ++k) piece.vertices.push_back(X * hull.vertices[hull.triangles[t][k]]);
    piece.triangles.emplace_back(base, base + 1, base + 2);
  }
  for (auto& v : box.parts[0].hull.vertices) v = X * v;
  ObjectSheetEntry entry{&box, {bottom, sides}, "open box"};
  ObjectSheetOptions o;
  const Image sheet = render_object_sheet(std::span(&entry, 1), o);
  ASSERT_EQ(sheet.width, 2 * o.frame_width);
  ASSERT_EQ(sheet.height, o.frame_height);
  const int caption = o.frame_height / 4;
  EXPECT_GT(count(foreground(sheet, 0, 0, o.frame_width, o.frame_height, caption)), 2000u);
  // The open top shows the inside (drawn from both sides), so the silhouettes agree.
  // Where the box's edges and its darker inside meet the background a pixel may count in one
  // half only: 0.9, not 1 (checked below: 5 pixels off is far less).
  EXPECT_GT(halves_overlap(sheet, o, 0), 0.9);
  // The measure tells a misplaced source: the same silhouette 5 pixels off overlaps less.
  const auto mask = foreground(sheet, 0, 0, o.frame_width, o.frame_height, caption);
  const auto shifted = foreground(sheet, 5, 0, o.frame_width, o.frame_height, caption);
  EXPECT_LT(overlap(mask, shifted), 0.85);
}

TEST(ObjectSheet, AFlatSourceIsDrawn) {
  // A flat 4 cm square (assimp-testmodels' concave_polygon.obj is one), whose wrap is a 1 cm
  // cube here: the source half shows the square, much larger than the cube, not the parts'
  // union the sheet falls back to for a source it cannot draw.
  objects::TriangleMesh square;
  square.vertices = {{-0.02, -0.02, 0}, {0.02, -0.02, 0}, {0.02, 0.02, 0}, {-0.02, 0.02, 0}};
  square.triangles = {{0, 1, 2}, {0, 2, 3}};
  const objects::ObjectModel cube = objects::make_box_object("cube", Vec3(0.01, 0.01, 0.01));
  ObjectSheetEntry entry{&cube, {square}, "flat"};
  ObjectSheetOptions o;
  const Image sheet = render_object_sheet(std::span(&entry, 1), o);
  const int caption = o.frame_height / 4;
  const std::size_t source = count(foreground(sheet, 0, 0, o.frame_width, o.frame_height, caption));
  const std::size_t parts =
      count(foreground(sheet, o.frame_width, 0, o.frame_width, o.frame_height, caption));
  EXPECT_GT(parts, 100u);
  EXPECT_GT(source, 4 * parts);
}

TEST(ObjectSheet, SpiderSourceMatchesItsParts) {
  const fs::path file = "/usr/share/assimp/models/OBJ/spider.obj";
  ASSERT_TRUE(fs::exists(file)) << "no assimp-testmodels: tools/install-deps installs it";
  TempDir tmp;
  std::string err;
  ASSERT_EQ(
      graspflow::testing::run_graspflow(fmt::format("objects --mesh {} --scale 0.0005 --out {}",
                                                    file.string(), (tmp / "set").string()),
                                        &err),
      0)
      << err;
  const objects::ObjectModel spider = objects::read_object(tmp / "set/spider.json");
  ObjectSheetEntry entry{&spider, {}, "spider"};
  for (auto& m : objects::read_mesh_file(file, 0.0005)) entry.source.push_back(m.mesh);
  ObjectSheetOptions o;
  const Image sheet = render_object_sheet(std::span(&entry, 1), o);
  EXPECT_GT(halves_overlap(sheet, o, 0), 0.8);
}

TEST(ObjectSheet, ObjectsSheetHasOnePanelPerImportedMesh) {
  const fs::path models = "/usr/share/assimp/models";
  ASSERT_TRUE(fs::exists(models / "OBJ/box.obj"))
      << "no assimp-testmodels: tools/install-deps installs it";
  TempDir tmp;
  fs::create_directories(tmp / "meshes/box");
  fs::copy_file(models / "OBJ/box.obj", tmp / "meshes/box/box.obj");
  fs::copy_file(models / "PLY/cube_binary.ply", tmp / "meshes/box/cube.ply");
  fs::copy_file(models / "invalid/malformed2.obj", tmp / "meshes/box/open_cube.obj");
  fs::copy_file(models / "invalid/empty.obj", tmp / "meshes/box/empty.obj");  // fails: no panel
  std::ofstream(tmp / "meshes.csv") << "mesh,scale\nbox/box,0.05\nbox/cube,0.04\n"
                                       "box/open_cube,0.06\n";
  std::string err, out;
  ASSERT_EQ(graspflow::testing::run_graspflow(
                fmt::format("objects --meshes {} --table {} --out {} -q -j 1 --sheet {}",
                            (tmp / "meshes").string(), (tmp / "meshes.csv").string(),
                            (tmp / "objs").string(), (tmp / "sheet.png").string()),
                &err, &out),
            0)
      << err;
  EXPECT_NE(out.find("sheet: " + (tmp / "sheet.png").string() + " (3 meshes)"), std::string::npos)
      << out;
  const Image sheet = read_png(tmp / "sheet.png");
  const ObjectSheetOptions o;  // the command's layout: 2 panels a row
  ASSERT_EQ(sheet.width, 2 * 2 * o.frame_width);
  ASSERT_EQ(sheet.height, 2 * o.frame_height);  // 3 panels: 2 rows
  const int caption = o.frame_height / 4;
  for (int i = 0; i < 3; ++i) {
    const int x0 = (i % 2) * 2 * o.frame_width, y0 = (i / 2) * o.frame_height;
    for (int half = 0; half < 2; ++half)
      EXPECT_GT(count(foreground(sheet, x0 + half * o.frame_width, y0, o.frame_width,
                                 o.frame_height, caption)),
                1000u)
          << "panel " << i << " half " << half;
    EXPECT_GT(halves_overlap(sheet, o, i), 0.9) << "panel " << i;
  }
  // The fourth cell is empty (white): no panel for the mesh that failed.
  const std::uint8_t* corner = sheet.pixel(3 * o.frame_width, o.frame_height + o.frame_height / 2);
  EXPECT_EQ(corner[0] + corner[1] + corner[2], 3 * 255);
  // Not for the built-in set.
  EXPECT_NE(graspflow::testing::run_graspflow(
                fmt::format("objects --out {} --sheet {}", (tmp / "gen").string(),
                            (tmp / "gen.png").string()),
                &err),
            0);
  EXPECT_NE(err.find("--sheet: applies to --mesh or --meshes only"), std::string::npos) << err;
}

}  // namespace
}  // namespace graspflow::render
