// Mesh repair and the import of a mesh folder (graspflow objects --meshes): every mesh ends with
// an outcome, good ones become a usable object set, reruns resume.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "graspflow/core/error.h"
#include "graspflow/objects/mesh.h"
#include "graspflow/objects/mesh_collection.h"
#include "graspflow/objects/mesh_import.h"
#include "graspflow/objects/object_io.h"
#include "test_support.h"

namespace graspflow::objects {
namespace {

namespace fs = std::filesystem;
using graspflow::testing::read_bytes;
using graspflow::testing::run_graspflow;
using graspflow::testing::TempDir;
using json = nlohmann::json;

const fs::path kAssimpModels = "/usr/share/assimp/models";  // Debian's assimp-testmodels

TriangleMesh box_mesh(const Vec3& size) {
  std::vector<Vec3> corners;
  for (int i = 0; i < 8; ++i)
    corners.emplace_back(i & 1 ? size.x() : 0.0, i & 2 ? size.y() : 0.0, i & 4 ? size.z() : 0.0);
  return convex_hull(corners);
}

void write_text(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

void write_box(const fs::path& file, const Vec3& size, const char* format) {
  fs::create_directories(file.parent_path());
  write_mesh_file(std::vector<NamedMesh>{{"box", box_mesh(size)}}, file, format);
}

// --- repair --------------------------------------------------------------------------------------

TEST(MeshRepair, ACubeMissingOneFaceIsClosedIntoTheExactCube) {
  TriangleMesh cube = box_mesh({0.1, 0.1, 0.1});
  cube.triangles.resize(10);  // one square face (two triangles) gone
  ASSERT_GT(cube.open_edge_count(), 0u);
  const MeshRepairReport report = repair_mesh(cube, {});
  EXPECT_TRUE(report.closed) << report.summary();
  EXPECT_EQ(report.filled_holes, 1u);
  EXPECT_EQ(report.added_triangles, 2u);
  EXPECT_NEAR(report.filled_area_fraction, 1.0 / 6.0, 1e-9);
  EXPECT_EQ(cube.open_edge_count(), 0u);
  EXPECT_NEAR(mass_properties(cube, 1.0).volume_m3, 1e-3, 1e-12);  // outward: positive volume
}

TEST(MeshRepair, DuplicateAndFlippedFacesAreFixed) {
  TriangleMesh cube = box_mesh({0.1, 0.2, 0.3});
  cube.triangles.push_back(cube.triangles[0]);            // a duplicate
  std::swap(cube.triangles[3][1], cube.triangles[3][2]);  // one flipped
  const MeshRepairReport report = repair_mesh(cube, {});
  EXPECT_TRUE(report.closed) << report.summary();
  EXPECT_GE(report.removed_faces, 1u);
  EXPECT_EQ(report.filled_holes, 0u);
  EXPECT_NEAR(mass_properties(cube, 1.0).volume_m3, 0.006, 1e-12);
}

TEST(MeshRepair, AnOpenSheetIsNotTurnedIntoASolid) {
  TriangleMesh half = box_mesh({0.1, 0.1, 0.1});
  half.triangles.resize(6);  // three faces of six
  const TriangleMesh before = half;
  const MeshRepairReport report = repair_mesh(half, {});
  EXPECT_FALSE(report.closed);
  EXPECT_CONTAINS(report.summary(), "over the limit of 20 %");
  EXPECT_EQ(half.triangles.size(), before.triangles.size());  // left as it was
}

TEST(MeshImport, MeshesThatArePiecesOfOneSurfaceAreWeldedNotHulledApart) {
  // A 10 x 6 x 4 cm box written as two groups of six triangles each (as ShapeNet's OBJ files group
  // one surface by material): neither group is closed, together they are the box.
  TempDir dir;
  const TriangleMesh box = box_mesh({0.1, 0.06, 0.04});
  TriangleMesh half_a = box, half_b = box;
  half_a.triangles.assign(box.triangles.begin(), box.triangles.begin() + 6);
  half_b.triangles.assign(box.triangles.begin() + 6, box.triangles.end());
  write_mesh_file(std::vector<NamedMesh>{{"paint", half_a}, {"metal", half_b}},
                  dir / "two_groups.obj", "objnomtl");
  const ImportedObject imported = import_mesh(dir / "two_groups.obj", {});
  EXPECT_EQ(imported.report.mesh_count, 2u);
  EXPECT_EQ(imported.report.method, "convex");
  EXPECT_EQ(imported.object.parts.size(), 1u);
  EXPECT_FALSE(imported.repair.attempted);  // welded, the surface is closed
  EXPECT_NEAR(imported.object.mass.volume_m3, 0.1 * 0.06 * 0.04, 1e-10);

  // Two closed convex meshes are a decomposition given in the file: two parts, as written.
  Pose shift = Pose::Identity();
  shift.translation() = Vec3(0.02, 0, 0);
  write_mesh_file(
      std::vector<NamedMesh>{{"a", box_mesh({0.02, 0.02, 0.02})}, {"b", box.transformed(shift)}},
      dir / "two_parts.obj", "objnomtl");
  const ImportedObject given = import_mesh(dir / "two_parts.obj", {});
  EXPECT_EQ(given.report.method, "given");
  EXPECT_EQ(given.object.parts.size(), 2u);
}

// --- the table ---------------------------------------------------------------------------------

TEST(MeshTable, CsvAndJsonGiveTheSameRowsAndErrorsNameTheLineAndColumn) {
  TempDir dir;
  write_text(dir / "t.csv",
             "mesh,scale,density_kg_m3,friction,category,split\n"
             "Mug/a.obj,0.001,,0.8,cup,unseen\n"
             "\n"
             "\"Box/b, c\",2,300,,,\n");
  write_text(dir / "t.json",
             R"([{"mesh": "Mug/a.obj", "scale": 0.001, "friction": 0.8, "category": "cup",
                  "split": "unseen"}, {"mesh": "Box/b, c", "scale": 2, "density_kg_m3": 300}])");
  for (const char* name : {"t.csv", "t.json"}) {
    const auto rows = read_mesh_table(dir / name);
    ASSERT_EQ(rows.size(), 2u) << name;
    const MeshTableRow& a = rows.at("Mug/a.obj");
    EXPECT_EQ(*a.scale, 0.001);
    EXPECT_FALSE(a.density_kg_m3);
    EXPECT_EQ(*a.friction, 0.8);
    EXPECT_EQ(*a.category, "cup");
    EXPECT_EQ(*a.split, "unseen");
    const MeshTableRow& b = rows.at("Box/b, c");
    EXPECT_EQ(*b.scale, 2);
    EXPECT_EQ(*b.density_kg_m3, 300);
    EXPECT_FALSE(b.split);
  }
  auto expect_error = [&](const std::string& text, const std::string& message) {
    write_text(dir / "bad.csv", text);
    SCOPED_TRACE(text);
    EXPECT_THROW_MESSAGE(read_mesh_table(dir / "bad.csv"), message);
  };
  expect_error("mesh,colour\na,red\n", "bad.csv:1: unknown column 'colour'");
  expect_error("mesh,scale\na,1\nb,-2\n", "bad.csv:3 column 'scale': must be a positive number");
  expect_error("mesh,split\na,test\n", "bad.csv:2 column 'split': must be train or unseen");
  expect_error("mesh,scale\na,1\na,2\n", "bad.csv:3: mesh 'a' is listed twice (also on line 2)");
  expect_error("mesh,scale\na\n", "bad.csv:2: 1 fields, the header has 2");
  expect_error("scale\n1\n", "no 'mesh' column");
}

TEST(MeshSplits, TheRuleHoldsOutATenthPerCategoryAndIsStableWhenMeshesAreAdded) {
  std::map<std::string, std::string> categories;
  for (int i = 0; i < 20; ++i) categories[fmt::format("mug/{}", i)] = "mug";
  for (int i = 0; i < 3; ++i) categories[fmt::format("pan/{}", i)] = "pan";
  categories["one/0"] = "one";
  const auto splits = assign_splits(categories, 7, 0.1);
  auto unseen = [&](const std::map<std::string, std::string>& s, const std::string& prefix) {
    int n = 0;
    for (const auto& [id, split] : s) n += id.starts_with(prefix) && split == "unseen";
    return n;
  };
  EXPECT_EQ(unseen(splits, "mug/"), 2);
  EXPECT_EQ(unseen(splits, "pan/"), 1);  // at least one of two or more
  EXPECT_EQ(splits.at("one/0"), "train");
  EXPECT_NE(assign_splits(categories, 8, 0.1), splits);  // the seed matters
  // Ten more mugs: the unseen ones stay unseen unless a new mesh ranks before them.
  auto more = categories;
  for (int i = 20; i < 30; ++i) more[fmt::format("mug/{}", i)] = "mug";
  const auto grown = assign_splits(more, 7, 0.1);
  EXPECT_EQ(unseen(grown, "mug/"), 3);
  int kept = 0;
  for (const auto& [id, split] : splits) kept += split == "unseen" && grown.at(id) == "unseen";
  EXPECT_GE(kept, 2);
}

// --- the collection ------------------------------------------------------------------------------

const MeshImportRecord& record_of(const MeshCollectionSummary& s, const std::string& mesh) {
  for (const auto& r : s.records)
    if (r.mesh == mesh) return r;
  throw Error("no record of " + mesh);
}

TEST(MeshCollection, GoodAndBadMeshesEachEndWithAnOutcomeAndTheGoodOnesAreASet) {
  ASSERT_TRUE(fs::exists(kAssimpModels / "invalid/OutOfMemory.off"))
      << "assimp-testmodels is not installed (tools/install-deps installs it)";
  TempDir dir;
  const fs::path meshes = dir / "meshes";
  write_box(meshes / "Mug/a.obj", {0.06, 0.04, 0.08}, "objnomtl");
  write_box(meshes / "Mug/b.stl", {0.05, 0.05, 0.05}, "stl");
  TriangleMesh open_cube = box_mesh({0.04, 0.04, 0.04});
  open_cube.triangles.resize(10);
  write_mesh_file(std::vector<NamedMesh>{{"open", open_cube}}, meshes / "Mug/c.ply", "ply");
  write_box(meshes / "Box/d.obj", {0.2, 0.1, 0.1}, "objnomtl");
  write_box(meshes / "bad/huge.obj", {30, 30, 30}, "objnomtl");
  write_text(meshes / "bad/empty.obj", "");
  fs::copy_file(kAssimpModels / "PLY/points.ply", meshes / "bad/points.ply");
  fs::copy_file(kAssimpModels / "invalid/malformed.obj", meshes / "bad/malformed.obj");
  fs::copy_file(kAssimpModels / "invalid/OutOfMemory.off", meshes / "bad/OutOfMemory.off");
  write_text(meshes / "notes.txt", "not a mesh\n");
  write_text(dir / "table.csv", "mesh,scale,split\nBox/d,0.5,unseen\n");

  MeshCollectionOptions options;
  options.meshes_dir = meshes;
  options.out_dir = dir / "objects";
  options.table = dir / "table.csv";
  options.parallel = 2;
  options.import.max_memory_mb = 512;
  options.progress = false;
  const MeshCollectionSummary s = import_mesh_collection(options);

  ASSERT_EQ(s.records.size(), 9u);  // notes.txt is not a mesh format
  EXPECT_EQ(s.imported, 4u);
  EXPECT_EQ(s.failed, 5u);
  for (const char* mesh : {"Mug/a.obj", "Mug/b.stl", "Mug/c.ply", "Box/d.obj"})
    EXPECT_EQ(record_of(s, mesh).outcome, "imported") << mesh << ": " << record_of(s, mesh).reason;
  EXPECT_CONTAINS(record_of(s, "Mug/c.ply").repair, "filled 1 hole(s)");
  EXPECT_EQ(record_of(s, "bad/huge.obj").failure, "too_large");
  EXPECT_EQ(record_of(s, "bad/empty.obj").failure, "unreadable");
  EXPECT_EQ(record_of(s, "bad/points.ply").failure, "empty");
  EXPECT_EQ(record_of(s, "bad/malformed.obj").failure, "unreadable");
  EXPECT_EQ(record_of(s, "bad/OutOfMemory.off").failure, "out_of_memory");
  for (const auto& r : s.records)
    if (!r.imported()) {
      EXPECT_CONTAINS(r.reason, r.mesh);  // names the file
      EXPECT_FALSE(fs::exists(options.out_dir / (r.name + ".json")));
    }

  // The set: imported objects only, names, categories, the table's scale and split.
  const std::vector<ObjectModel> set = read_object_set(options.out_dir);
  ASSERT_EQ(set.size(), 4u);
  std::map<std::string, const ObjectModel*> by_name;
  for (const auto& o : set) by_name[o.name] = &o;
  ASSERT_TRUE(by_name.count("Box_d") && by_name.count("Mug_a") && by_name.count("Mug_c"));
  EXPECT_EQ(by_name["Box_d"]->category, "Box");
  EXPECT_EQ(by_name["Box_d"]->split, "unseen");
  EXPECT_NEAR(by_name["Box_d"]->bounds().sizes().x(), 0.1, 1e-6);  // 0.2 m at scale 0.5
  EXPECT_EQ(by_name["Mug_a"]->category, "Mug");
  EXPECT_NEAR(by_name["Mug_c"]->mass.volume_m3, 0.04 * 0.04 * 0.04, 1e-9);  // repaired, exact
  int mug_unseen = 0;
  for (const auto& o : set) mug_unseen += o.category == "Mug" && o.split == "unseen";
  EXPECT_EQ(mug_unseen, 1);

  const json report = json::parse(read_bytes(options.out_dir / "import_report.json"));
  EXPECT_EQ(report["schema"], kImportReportSchema);
  EXPECT_EQ(report["counts"]["failed"], 5);
  EXPECT_EQ(report["meshes"].size(), 9u);
  EXPECT_EQ(report["meshes"][0]["mesh"], "Box/d.obj");
  EXPECT_EQ(report["meshes"][0]["decomposition"]["parts"], 1);
  const std::string table = format_import_table(s);
  EXPECT_CONTAINS(table, "bad/OutOfMemory.off");
  EXPECT_CONTAINS(table, "9 meshes: 4 imported, 0 reused from an earlier run, 5 failed");

  // A rerun changes nothing and imports nothing.
  const std::string a_bytes = read_bytes(options.out_dir / "Mug_a.obj");
  const auto a_time = fs::last_write_time(options.out_dir / "Mug_a.obj");
  const MeshCollectionSummary again = import_mesh_collection(options);
  EXPECT_EQ(again.imported, 0u);
  EXPECT_EQ(again.reused, 4u);
  EXPECT_EQ(record_of(again, "bad/huge.obj").outcome, "failed_before");
  EXPECT_EQ(fs::last_write_time(options.out_dir / "Mug_a.obj"), a_time);

  // A changed mesh is imported again, a removed one leaves the set, a fixed table retries.
  write_box(meshes / "Mug/b.stl", {0.03, 0.05, 0.05}, "stl");
  fs::remove(meshes / "Mug/a.obj");
  write_text(dir / "table.csv", "mesh,scale,split\nBox/d,0.5,unseen\nbad/huge,0.001,\n");
  const MeshCollectionSummary changed = import_mesh_collection(options);
  EXPECT_EQ(changed.records.size(), 8u);
  EXPECT_EQ(record_of(changed, "Mug/b.stl").outcome, "imported");
  EXPECT_EQ(record_of(changed, "bad/huge.obj").outcome, "imported");
  EXPECT_EQ(record_of(changed, "Mug/c.ply").outcome, "reused");
  EXPECT_EQ(changed.stale_removed, 1u);
  EXPECT_FALSE(fs::exists(options.out_dir / "Mug_a.obj"));
  EXPECT_EQ(read_object_set(options.out_dir).size(), 4u);
  EXPECT_NE(read_bytes(options.out_dir / "Mug_c.obj"), "");
  EXPECT_NE(a_bytes, "");
}

TEST(MeshCollection, AMeshOverItsTimeIsKilledAndNamedAndTheOthersGoOn) {
  TempDir dir;
  write_box(dir / "meshes/a.obj", {0.05, 0.05, 0.05}, "objnomtl");
  write_box(dir / "meshes/b.obj", {0.05, 0.06, 0.07}, "objnomtl");
  MeshCollectionOptions options;
  options.meshes_dir = dir / "meshes";
  options.out_dir = dir / "objects";
  options.progress = false;
  options.import.timeout_s = 1e-4;  // a mesh import takes milliseconds at least
  const MeshCollectionSummary s = import_mesh_collection(options);
  for (const auto& r : s.records) {
    EXPECT_EQ(r.outcome, "timeout");
    EXPECT_CONTAINS(r.reason, "timed out after");
  }
  EXPECT_FALSE(fs::exists(dir / "objects/index.json"));  // nothing imported: not a set
  EXPECT_TRUE(fs::exists(dir / "objects/import_report.json"));
  options.import.timeout_s = 60;  // the settings changed: both are tried again
  const MeshCollectionSummary retried = import_mesh_collection(options);
  EXPECT_EQ(retried.imported, 2u);
  EXPECT_EQ(read_object_set(dir / "objects").size(), 2u);
}

TEST(MeshCollection, AKilledImportLeavesNoSetAndNoWorkersAndTheRerunFinishesIt) {
  TempDir dir;
  const fs::path meshes = dir / "meshes";
  write_box(meshes / "a_box.obj", {0.05, 0.05, 0.05}, "objnomtl");
  std::string table = "mesh,scale\n";
  for (int k = 0; k < 3; ++k) {  // about 2 s each: decomposed into 64 parts
    fs::copy_file(kAssimpModels / "OBJ/WusonOBJ.obj", meshes / fmt::format("wuson_{}.obj", k));
    table += fmt::format("wuson_{},0.03\n", k);
  }
  write_text(dir / "t.csv", table);
  const std::string args =
      fmt::format("objects --meshes {} --table {} --out {} -j1 -q", meshes.string(),
                  (dir / "t.csv").string(), (dir / "objects").string());
  const int status = std::system(
      fmt::format("timeout -s KILL 4 {} {} > /dev/null 2>&1", GRASPFLOW_BIN, args).c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 137) << "not killed: " << status;
  EXPECT_FALSE(fs::exists(dir / "objects/index.json"));  // not a set
  EXPECT_TRUE(fs::exists(dir / "objects/a_box.json"));   // but the first mesh is kept
  std::string err, out;
  // At once: the killed run's workers died with it and hold no lock.
  ASSERT_EQ(run_graspflow(args, &err, &out), 0) << err;
  EXPECT_CONTAINS(out, "a_box.obj                                reused");
  EXPECT_EQ(read_object_set(dir / "objects").size(), 4u);
  for (const auto& entry : fs::directory_iterator(dir / "objects"))
    EXPECT_NOT_CONTAINS(entry.path().filename().string(), ".tmp.");
}

TEST(MeshCollection, TheCommandExitsZeroWithWarningsOneWhenNothingImportsAndChecksItsInput) {
  TempDir dir;
  write_box(dir / "meshes/Cup/a.obj", {0.05, 0.05, 0.05}, "objnomtl");
  write_text(dir / "meshes/Cup/broken.obj", "");
  std::string err, out;
  EXPECT_EQ(run_graspflow(fmt::format("objects --meshes {} --out {} -q", (dir / "meshes").string(),
                                      (dir / "objects").string()),
                          &err, &out),
            0)
      << err;
  EXPECT_CONTAINS(err, "warning: 1 of 2 meshes failed");
  EXPECT_CONTAINS(out, "Cup/broken.obj");
  EXPECT_CONTAINS(out, "object set: ");

  write_text(dir / "bad/x.stl", "solid x\nendsolid x\n");
  EXPECT_EQ(run_graspflow(fmt::format("objects --meshes {} --out {} -q", (dir / "bad").string(),
                                      (dir / "bad_out").string()),
                          &err),
            1);
  EXPECT_CONTAINS(err, "no mesh could be imported");

  write_text(dir / "t.csv", "mesh,scale\nCup/a,zero\n");
  EXPECT_EQ(run_graspflow(
                fmt::format("objects --meshes {} --table {} --out {} -q", (dir / "meshes").string(),
                            (dir / "t.csv").string(), (dir / "t_out").string()),
                &err),
            1);
  EXPECT_CONTAINS(err, "t.csv:2 column 'scale': must be a positive number, got 'zero'");
  EXPECT_FALSE(fs::exists(dir / "t_out"));  // nothing written for a bad table

  write_text(dir / "t2.csv", "mesh,scale\nCup/missing,1\n");
  EXPECT_EQ(run_graspflow(
                fmt::format("objects --meshes {} --table {} --out {} -q", (dir / "meshes").string(),
                            (dir / "t2.csv").string(), (dir / "t2_out").string()),
                &err),
            1);
  EXPECT_CONTAINS(err, "t2.csv:2: mesh 'Cup/missing' is not under");

  // A folder that is neither empty nor an earlier import is refused.
  write_text(dir / "other/file.txt", "mine\n");
  EXPECT_EQ(run_graspflow(fmt::format("objects --meshes {} --out {} -q", (dir / "meshes").string(),
                                      (dir / "other").string()),
                          &err),
            1);
  EXPECT_CONTAINS(err, "is not the output of an earlier 'objects --meshes'");
}

}  // namespace
}  // namespace graspflow::objects
