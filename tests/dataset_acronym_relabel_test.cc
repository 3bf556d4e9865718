// graspflow label --acronym, compare --acronym and slurm label --acronym on small ACRONYM-layout
// fixtures built here (a folder of files with flex groups and a mesh root): the outputs keep
// every input dataset and add the mujoco group; the labels are label --poses' labels; bad files
// are reported and the rest relabeled; reruns skip complete outputs and redo changed inputs;
// tasks split the files; the pooled comparison is the sum of the files'.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <set>

#include "graspflow/core/h5.h"
#include "graspflow/core/hash.h"
#include "graspflow/core/job_lock.h"
#include "graspflow/dataset/acronym_relabel.h"
#include "graspflow/dataset/label_compare.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/objects/mesh_import.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/sim/labeler.h"
#include "test_support.h"

namespace graspflow::dataset {
namespace {

using namespace graspflow::sim;  // the records and the physics that the files hold

using graspflow::testing::kill_when_exists;
using graspflow::testing::read_bytes;
using graspflow::testing::run_graspflow;
using graspflow::testing::start_graspflow;
using graspflow::testing::TempDir;
using json = nlohmann::json;
namespace fs = std::filesystem;

// A top-down grasp (approach -z of O, closing along x of O rotated by `yaw_deg` about z) with the
// pad centre at `pad_O`.
Pose top_down(double yaw_deg, const Vec3& pad_O) {
  const double yaw = yaw_deg * std::numbers::pi / 180;
  Pose X_OG = Pose::Identity();
  const Vec3 x(std::cos(yaw), std::sin(yaw), 0), z(0, 0, -1);
  X_OG.linear().col(0) = x;
  X_OG.linear().col(1) = z.cross(x);
  X_OG.linear().col(2) = z;
  X_OG.translation() = pad_O - X_OG.linear() * Vec3(0, 0, grasp_frame::kTcpZ);
  return X_OG;
}

// Grasps of every kind on an object about `half_height` tall above and below its centre: held
// ones across its middle, empty ones beside it, colliding ones with the palm in it.
std::vector<Pose> fixture_poses(double half_height, int count) {
  // The pads 12 mm below the top face (they reach 9 mm further down).
  std::vector<Pose> poses;
  for (int i = 0; i < count; ++i) {
    switch (i % 4) {
      case 0:
      case 1:
        poses.push_back(top_down(37.0 * i, Vec3(0.002 * (i % 3), 0, half_height - 0.012)));
        break;
      case 2:
        poses.push_back(top_down(20.0 * i, Vec3(0.25, 0.01 * i, 0)));  // empty
        break;
      default:
        // The palm (z 0 to 0.058 in G) at the object's centre.
        poses.push_back(top_down(15.0 * i, Vec3(0, 0, -grasp_frame::kTcpZ + 0.01)));
    }
  }
  return poses;
}

struct FixtureObject {
  std::string file;       // the ACRONYM file's name
  std::string mesh_file;  // /object/file, relative to the mesh root
  double scale = 1;
  std::vector<Pose> poses;
};

// An ACRONYM-layout file (REFERENCE.md: ACRONYM's HDF5 layout) with a flex group of seeded
// labels and motions.
void write_acronym_file(const fs::path& path, const FixtureObject& o, std::uint64_t seed = 1) {
  h5::File file = h5::File::create(path);
  const h5::Location root = file.root();
  objects::write_grasp_poses(h5::group(root, "grasps"), o.poses);
  const h5::Location flex = h5::group(root, "grasps/qualities/flex");
  const std::size_t n = o.poses.size();
  std::vector<std::int64_t> held;
  std::vector<double> motion;
  for (std::size_t i = 0; i < n; ++i) {
    held.push_back(static_cast<std::int64_t>((i * 7 + seed) % 3 == 0));
    motion.push_back(0.001 * static_cast<double>(i) + 1e-4 * static_cast<double>(seed));
  }
  h5::write<std::int64_t>(flex, "object_in_gripper", held, {n});
  for (const char* name :
       {"object_motion_during_closing_linear", "object_motion_during_closing_angular",
        "object_motion_during_shaking_linear", "object_motion_during_shaking_angular"})
    h5::write<double>(flex, name, motion, {n});
  const h5::Location gripper = h5::group(root, "gripper");
  h5::write_string(gripper, "type", "panda");
  const std::vector<double> configuration{0.04};
  h5::write<double>(gripper, "configuration", configuration, {1});
  const h5::Location object = h5::group(root, "object");
  h5::write_string(object, "file", o.mesh_file);
  auto scalar = [&](const char* key, double value) {
    h5::write<double>(object, key, std::span<const double>(&value, 1), {});
  };
  scalar("scale", o.scale);
  scalar("density", 150);
  scalar("friction", 1);
  scalar("mass", 0.1);
  scalar("volume", 1e-4);
  const std::vector<double> com{0, 0, 0}, inertia{1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-4};
  h5::write<double>(object, "com", com, {3});
  h5::write<double>(object, "inertia", inertia, {3, 3});
  h5::set_attr(object, "note", std::string("kept as it is"));
  file.close();
}

// The fixture: IN/{Bad_layout_1.h5, Box_abc_0.5.h5, Can_def_1.h5, Mug_gone_1.h5} over the mesh
// root MESHES/meshes/{Box/abc.obj, Can/def.obj}; the mug's mesh is missing and the bad file has
// no grasps/transforms. Sorted: Bad_layout, Box, Can, Mug.
struct Fixture {
  fs::path in, meshes;
  FixtureObject box{"Box_abc_0.5.h5", "meshes/Box/abc.obj", 0.5, fixture_poses(0.03, 8)};
  FixtureObject can{"Can_def_1.h5", "meshes/Can/def.obj", 1.0, fixture_poses(0.05, 6)};
  FixtureObject mug{"Mug_gone_1.h5", "meshes/Mug/gone.obj", 1.0, fixture_poses(0.04, 4)};

  explicit Fixture(const fs::path& root) : in(root / "in"), meshes(root / "meshes_root") {
    fs::create_directories(in);
    fs::create_directories(meshes / "meshes/Box");
    fs::create_directories(meshes / "meshes/Can");
    // The box's mesh file is in units of half a metre: scale 0.5 gives 5 x 4 x 6 cm.
    const objects::ObjectModel box_model = objects::make_box_object("b", Vec3(0.10, 0.08, 0.12));
    objects::write_mesh_file(std::vector<objects::NamedMesh>{{"box", box_model.parts.at(0).hull}},
                             meshes / box.mesh_file, "objnomtl");
    const objects::ObjectModel can_model = objects::make_cylinder_object("c", 0.025, 0.1, 24);
    objects::write_mesh_file(std::vector<objects::NamedMesh>{{"can", can_model.parts.at(0).hull}},
                             meshes / can.mesh_file, "objnomtl");
    write_acronym_file(in / box.file, box);
    write_acronym_file(in / can.file, can);
    write_acronym_file(in / mug.file, mug);
    h5::File bad = h5::File::create(in / "Bad_layout_1.h5");
    const std::vector<double> mass{0.1};
    h5::write<double>(h5::group(bad.root(), "object"), "mass", mass, {1});
    bad.close();
  }
  std::string args(const fs::path& out) const {
    return fmt::format("label --acronym {} --meshes {} --out {} -q", in.string(), meshes.string(),
                       out.string());
  }
};

std::map<std::string, std::string> digests_outside_ours(const fs::path& file) {
  const h5::File f = h5::File::open_read(file);
  std::map<std::string, std::string> out;
  for (const auto& [key, digest] : h5::content_digests(f.root()))
    if (!key.starts_with("grasps/qualities/mujoco") && !key.starts_with("graspflow"))
      out.emplace(key, digest);
  return out;
}

json read_json(const fs::path& path) { return json::parse(read_bytes(path)); }

const json& file_entry(const json& report, const std::string& name) {
  for (const json& f : report["files"])
    if (f["file"] == name) return f;
  static const json none;
  ADD_FAILURE() << "no entry for " << name << " in " << report.dump(1);
  return none;
}

TEST(AcronymRelabel, KeepsTheInputAddsMujocoLabelsAsLabelPosesAndReportsBadFiles) {
  TempDir tmp;
  const Fixture fx(tmp.path());
  const fs::path out = tmp / "out";
  std::string err, stdout_text;
  ASSERT_EQ(run_graspflow(fx.args(out) + " --threads 2", &err, &stdout_text), 0) << err;
  EXPECT_CONTAINS(err, "warning: 2 of 4 files failed");
  EXPECT_CONTAINS(stdout_text, "relabeled 2 files (14 grasps)");

  // The report lists every input with its outcome.
  const json report = read_json(out / "relabel_report.json");
  EXPECT_EQ(report["schema"], "graspflow.relabel_report");
  EXPECT_EQ(report["schema_version"], 1);
  ASSERT_EQ(report["files"].size(), 4u);
  EXPECT_EQ(report["totals"]["relabeled"], 2);
  EXPECT_EQ(report["totals"]["failed"], 2);
  EXPECT_EQ(report["totals"]["grasps_labeled"], 14);
  const json& mug = file_entry(report, fx.mug.file);
  EXPECT_EQ(mug["status"], "failed");
  EXPECT_CONTAINS(mug["reason"].get<std::string>(), "meshes/Mug/gone.obj");
  EXPECT_CONTAINS(mug["reason"].get<std::string>(), "is missing");
  const json& bad = file_entry(report, "Bad_layout_1.h5");
  EXPECT_EQ(bad["status"], "failed");
  EXPECT_CONTAINS(bad["reason"].get<std::string>(), "no dataset 'grasps/transforms'");
  EXPECT_FALSE(fs::exists(out / fx.mug.file));
  EXPECT_FALSE(fs::exists(out / "Bad_layout_1.h5"));

  for (const FixtureObject* o : {&fx.box, &fx.can}) {
    SCOPED_TRACE(o->file);
    const fs::path input = fx.in / o->file, output = out / o->file;
    const json& entry = file_entry(report, o->file);
    EXPECT_EQ(entry["status"], "relabeled");
    EXPECT_EQ(entry["grasps"], o->poses.size());
    // Every dataset and attribute of the input, unchanged (values, types, shapes).
    const auto expected = digests_outside_ours(input);
    EXPECT_EQ(digests_outside_ours(output), expected);
    EXPECT_TRUE(expected.count("grasps/qualities/flex/object_in_gripper"));
    EXPECT_TRUE(expected.count("object/file"));
    EXPECT_TRUE(expected.count("object@note"));
    const h5::File in_file = h5::File::open_read(input), out_file = h5::File::open_read(output);
    EXPECT_EQ(h5::read<std::int64_t>(out_file.root(), "grasps/qualities/flex/object_in_gripper"),
              h5::read<std::int64_t>(in_file.root(), "grasps/qualities/flex/object_in_gripper"));
    EXPECT_EQ(h5::read<double>(out_file.root(), "grasps/transforms"),
              h5::read<double>(in_file.root(), "grasps/transforms"));
    // The mujoco group: N entries of ACRONYM's names and types, and its provenance.
    const h5::Location q = h5::group(out_file.root(), "grasps/qualities/mujoco");
    const std::vector<std::int64_t> held = h5::read<std::int64_t>(q, "object_in_gripper");
    ASSERT_EQ(held.size(), o->poses.size());
    for (const char* name :
         {"object_motion_during_closing_linear", "object_motion_during_closing_angular",
          "object_motion_during_shaking_linear", "object_motion_during_shaking_angular"})
      EXPECT_EQ(h5::read<double>(q, name).size(), o->poses.size()) << name;
    EXPECT_EQ(h5::attr_string(q, "schema"), "graspflow.acronym_relabel");
    EXPECT_EQ(h5::attr_string(q, "source_digest"), file_digest(input));
    EXPECT_EQ(h5::attr_string(q, "mesh_file"), o->mesh_file);
    EXPECT_CONTAINS(h5::attr_string(q, "config"), "timestep_s");
    EXPECT_EQ(h5::attr_int(q, "seed"), 1);
    EXPECT_TRUE(h5::has_attr(q, "graspflow_version"));
    EXPECT_EQ(h5::digest_problem(q), "");

    // Without --config, the ACRONYM preset (FleX's robust labels), as `config label-acronym`.
    EXPECT_EQ(h5::attr_string(q, "config"), config_to_yaml(acronym_label_config()));
    EXPECT_CONTAINS(h5::attr_string(q, "config"), "replicas: 5");
    // Beside the label, the share of replicas held (0 without replicas: collision, empty).
    const std::vector<double> fraction = h5::read<double>(q, "success_fraction");
    ASSERT_EQ(fraction.size(), o->poses.size());
    const h5::Location own = h5::group(out_file.root(), "graspflow/qualities/mujoco");
    const std::vector<std::int32_t> successes = h5::read<std::int32_t>(own, "replica_successes");
    const std::vector<std::int32_t> trials = h5::read<std::int32_t>(own, "replica_trials");
    for (std::size_t i = 0; i < fraction.size(); ++i) {
      EXPECT_LE(trials[i], 5) << i;
      EXPECT_EQ(fraction[i], trials[i] ? static_cast<double>(successes[i]) / trials[i] : 0.0) << i;
      EXPECT_EQ(held[i] == 1, trials[i] > 0 && 2 * successes[i] >= trials[i]) << i;
    }

    // The same labels as graspflow label --poses on the same mesh, scale and config (the
    // preset's file, configs/label-acronym.yaml).
    const fs::path direct = tmp / ("direct-" + o->file);
    ASSERT_EQ(run_graspflow(fmt::format("label --mesh {} --scale {} --poses {} --out {} -q "
                                        "--config {}/configs/label-acronym.yaml",
                                        (fx.meshes / o->mesh_file).string(), o->scale,
                                        input.string(), direct.string(), GRASPFLOW_SOURCE_DIR),
                            &err),
              0)
        << err;
    const LabelSet expected_labels = read_labels(direct);
    const LabelSet relabeled = read_labels(output, {"mujoco", ""});
    EXPECT_EQ(relabeled.held, expected_labels.held);
    EXPECT_EQ(relabeled.outcome, expected_labels.outcome);  // /graspflow/qualities/mujoco/outcome
    // Not trivially constant: the fixture has held, empty and colliding grasps.
    std::set<std::int8_t> outcomes(relabeled.outcome.begin(), relabeled.outcome.end());
    EXPECT_GE(outcomes.size(), 3u);
    std::uint64_t n_held = 0;
    for (std::int64_t h : held) n_held += h;
    EXPECT_EQ(entry["held"], n_held);
  }

  // An ACRONYM reader (h5py, as acronym_tools.load_grasps) sees both quality groups.
  const std::string check = fmt::format(
      "/usr/bin/python3 -c \"import h5py, numpy as np, sys\n"
      "f = h5py.File(sys.argv[1], 'r')\n"
      "T = f['grasps/transforms'][()]\n"
      "assert T.shape == (8, 4, 4) and T.dtype == np.float64\n"
      "assert sorted(f['grasps/qualities'].keys()) == ['flex', 'mujoco'], "
      "list(f['grasps/qualities'])\n"
      "for g in ('flex', 'mujoco'):\n"
      "    s = f['grasps/qualities/' + g + '/object_in_gripper'][()]\n"
      "    assert s.shape == (8,) and s.dtype == np.int64 and set(s.tolist()) <= {{0, 1}}, g\n"
      "    for k in ('closing_linear', 'closing_angular', 'shaking_linear', 'shaking_angular'):\n"
      "        d = f['grasps/qualities/' + g + '/object_motion_during_' + k]\n"
      "        assert d.shape == (8,) and d.dtype == np.float64, (g, k)\n"
      "p = f['grasps/qualities/mujoco/success_fraction'][()]\n"
      "assert p.shape == (8,) and p.dtype == np.float64 and ((p >= 0) & (p <= 1)).all()\n"
      "o = f['graspflow/qualities/mujoco/outcome'][()]\n"
      "m = f['grasps/qualities/mujoco/object_in_gripper'][()]\n"
      "assert ((o == 0) == (m == 1)).all()\n"
      "mesh = f['object/file'][()]\n"
      "assert (mesh.decode() if isinstance(mesh, bytes) else mesh) == 'meshes/Box/abc.obj'\n"
      "assert float(f['object/scale'][()]) == 0.5\n"
      "print('ok')\" {} > {} 2>&1",
      (out / fx.box.file).string(), (tmp / "py.log").string());
  EXPECT_EQ(std::system(check.c_str()), 0) << read_bytes(tmp / "py.log");

  // A rerun skips the complete outputs (not rewritten) and redoes the one whose input changed;
  // a killed run's temporary file goes.
  const std::string box_bytes = read_bytes(out / fx.box.file);
  const std::string can_bytes = read_bytes(out / fx.can.file);
  std::ofstream(out / (fx.can.file + ".tmp.host.123.0")) << "half an output";
  ASSERT_EQ(run_graspflow(fx.args(out), &err, &stdout_text), 0) << err;
  EXPECT_FALSE(fs::exists(out / (fx.can.file + ".tmp.host.123.0")));
  json rerun = read_json(out / "relabel_report.json");
  EXPECT_EQ(file_entry(rerun, fx.box.file)["status"], "complete");
  EXPECT_EQ(file_entry(rerun, fx.can.file)["status"], "complete");
  EXPECT_EQ(file_entry(rerun, fx.box.file)["held"], file_entry(report, fx.box.file)["held"]);
  EXPECT_EQ(rerun["totals"]["grasps_labeled"], 0);
  EXPECT_EQ(read_bytes(out / fx.box.file), box_bytes);
  write_acronym_file(fx.in / fx.can.file, fx.can, 2);  // other flex values
  ASSERT_EQ(run_graspflow(fx.args(out), &err, &stdout_text), 0) << err;
  rerun = read_json(out / "relabel_report.json");
  EXPECT_EQ(file_entry(rerun, fx.box.file)["status"], "complete");
  const json& can = file_entry(rerun, fx.can.file);
  EXPECT_EQ(can["status"], "relabeled");
  EXPECT_CONTAINS(can["reason"].get<std::string>(), "another version of the input");
  EXPECT_NE(read_bytes(out / fx.can.file), can_bytes);
  EXPECT_EQ(digests_outside_ours(out / fx.can.file), digests_outside_ours(fx.in / fx.can.file));
  EXPECT_EQ(read_bytes(out / fx.box.file), box_bytes);
  // Another label config redoes everything that was made with the old one.
  std::ofstream(tmp / "label.yaml") << "seed: 5\n";
  ASSERT_EQ(run_graspflow(fx.args(out) + " --config " + (tmp / "label.yaml").string(), &err), 0)
      << err;
  rerun = read_json(out / "relabel_report.json");
  EXPECT_EQ(rerun["totals"]["relabeled"], 2);
  EXPECT_CONTAINS(file_entry(rerun, fx.box.file)["reason"].get<std::string>(),
                  "another label config");

  // compare --acronym: per file and pooled, the pooled counts the sum of the files'.
  ASSERT_EQ(run_graspflow(fmt::format("compare --acronym {} --json {}", out.string(),
                                      (tmp / "cmp.json").string()),
                          &err, &stdout_text),
            0)
      << err;
  EXPECT_CONTAINS(stdout_text, "pooled");
  const json cmp = read_json(tmp / "cmp.json");
  EXPECT_EQ(cmp["schema"], "graspflow.compare_acronym");
  EXPECT_EQ(cmp["schema_version"], 1);
  EXPECT_EQ(cmp["quality_a"], "flex");
  EXPECT_EQ(cmp["quality_b"], "mujoco");
  ASSERT_EQ(cmp["files"].size(), 2u);
  EXPECT_TRUE(cmp["skipped"].empty());
  std::uint64_t n = 0;
  for (const char* cell :
       {"a_held_b_held", "a_held_b_dropped", "a_dropped_b_held", "a_dropped_b_dropped"}) {
    std::uint64_t sum = 0;
    for (const json& f : cmp["files"]) sum += f["confusion"][cell].get<std::uint64_t>();
    EXPECT_EQ(cmp["pooled"]["confusion"][cell], sum) << cell;
    n += sum;
  }
  EXPECT_EQ(n, 14u);
  EXPECT_EQ(cmp["pooled"]["n"], 14);
  // Each file's figures are those of comparing its two groups directly.
  for (const json& f : cmp["files"]) {
    const fs::path file = out / f["file"].get<std::string>();
    const CompareReport direct =
        compare_labels(read_labels(file, {"flex", ""}), read_labels(file, {"mujoco", ""}), {});
    EXPECT_EQ(f["confusion"]["a_held_b_dropped"], direct.overall.counts[1][0]);
    EXPECT_EQ(f["confusion"]["a_dropped_b_held"], direct.overall.counts[0][1]);
  }
  // A quality group no file has: every file skipped, exit 1.
  EXPECT_EQ(run_graspflow(fmt::format("compare --acronym {} --quality-b physx", out.string()), &err,
                          &stdout_text),
            1);
  EXPECT_CONTAINS(err, "no file could be compared");
}

// A file as h5py writes one (fixed-length byte string for /object/file, numpy scalars), built
// from the box's file: relabeled like the original.
TEST(AcronymRelabel, AFileWrittenWithH5pyIsRelabeledLikeOurs) {
  TempDir tmp;
  const Fixture fx(tmp.path());
  fs::create_directories(tmp / "py_in");
  const std::string make = fmt::format(
      "/usr/bin/python3 -c \"import h5py, numpy as np, sys\n"
      "src = h5py.File(sys.argv[1], 'r')\n"
      "f = h5py.File(sys.argv[2], 'w')\n"
      "f['grasps/transforms'] = src['grasps/transforms'][()]\n"
      "for k in src['grasps/qualities/flex']:\n"
      "    f['grasps/qualities/flex/' + k] = src['grasps/qualities/flex/' + k][()]\n"
      "f['gripper/type'] = np.bytes_('panda')\n"
      "f['gripper/configuration'] = np.array([0.04])\n"
      "f['object/file'] = np.bytes_('meshes/Box/abc.obj')\n"
      "for k, v in (('scale', 0.5), ('density', 150.0), ('friction', 1.0), ('mass', 0.1)):\n"
      "    f['object/' + k] = np.float64(v)\n"
      "assert f['object/file'].dtype.kind == 'S'\n"
      "f.close()\" {} {} > {} 2>&1",
      (fx.in / fx.box.file).string(), (tmp / "py_in" / fx.box.file).string(),
      (tmp / "py.log").string());
  ASSERT_EQ(std::system(make.c_str()), 0) << read_bytes(tmp / "py.log");
  std::string err;
  ASSERT_EQ(run_graspflow(
                fmt::format("label --acronym {} --meshes {} --out {} -q", (tmp / "py_in").string(),
                            fx.meshes.string(), (tmp / "py_out").string()),
                &err),
            0)
      << err;
  ASSERT_EQ(run_graspflow(
                fmt::format("label --mesh {} --scale 0.5 --poses {} --out {} -q "
                            "--config {}/configs/label-acronym.yaml",
                            (fx.meshes / fx.box.mesh_file).string(), (fx.in / fx.box.file).string(),
                            (tmp / "direct.h5").string(), GRASPFLOW_SOURCE_DIR),
                &err),
            0)
      << err;
  EXPECT_EQ(read_labels(tmp / "py_out" / fx.box.file, {"mujoco", ""}).held,
            read_labels(tmp / "direct.h5").held);
  EXPECT_EQ(digests_outside_ours(tmp / "py_out" / fx.box.file),
            digests_outside_ours(tmp / "py_in" / fx.box.file));
}

// Issue 24 item 2: a run killed (SIGKILL) between two files resumes through the resumable-job
// mechanism: what it finished is complete and not redone, the rest is relabeled, no temporary
// file stays, and every output equals an uninterrupted run's, byte for byte.
TEST(AcronymRelabel, AKilledRunResumesToTheOutputsOfAnUninterruptedRun) {
  TempDir tmp;
  const Fixture fx(tmp.path());
  const fs::path in = tmp / "box_files";
  fs::create_directories(in);
  std::vector<std::string> names;
  for (int k = 0; k < 4; ++k) {  // about a second each with one thread
    FixtureObject box = fx.box;
    box.file = fmt::format("Box_{}.h5", k);
    box.poses = fixture_poses(0.03, 60);
    write_acronym_file(in / box.file, box, static_cast<std::uint64_t>(k + 1));
    names.push_back(box.file);
  }
  auto args = [&](const fs::path& out) {
    return fmt::format("label --acronym {} --meshes {} --out {} --threads 1 -q", in.string(),
                       fx.meshes.string(), out.string());
  };
  std::string err;
  ASSERT_EQ(run_graspflow(args(tmp / "whole"), &err), 0) << err;
  const fs::path out = tmp / "killed";
  ASSERT_TRUE(kill_when_exists(start_graspflow(args(out)), out / names[0]))
      << "the run ended before it could be killed";
  EXPECT_FALSE(fs::exists(out / names[3])) << "killed too late to test a resume";
  const std::string first = read_bytes(out / names[0]);

  ASSERT_EQ(run_graspflow(args(out), &err), 0) << err;
  const json report = read_json(out / "relabel_report.json");
  EXPECT_EQ(file_entry(report, names[0])["status"], "complete");
  EXPECT_EQ(file_entry(report, names[3])["status"], "relabeled");
  EXPECT_EQ(read_bytes(out / names[0]), first) << "a complete output was rewritten";
  for (const std::string& name : names)
    EXPECT_EQ(read_bytes(out / name), read_bytes(tmp / "whole" / name)) << name;
  for (const auto& entry : fs::directory_iterator(out))
    EXPECT_NOT_CONTAINS(entry.path().filename().string(), ".tmp.");
}

TEST(AcronymRelabel, TasksSplitTheFilesAndBadRunsExitOne) {
  TempDir tmp;
  const Fixture fx(tmp.path());
  const fs::path out = tmp / "out";
  std::string err, stdout_text;
  fs::create_directories(out);
  {
    // A run owning OUT keeps every other run out, a whole run or a task.
    const JobLock run = JobLock::whole_folder(out, "the test's own run");
    EXPECT_EQ(run_graspflow(fx.args(out), &err), 1);
    EXPECT_CONTAINS(err, "is in use by the test's own run");
    EXPECT_EQ(run_graspflow(fx.args(out) + " --task-index 0 --task-count 2", &err), 1);
    EXPECT_CONTAINS(err, "is in use by the test's own run");
  }
  EXPECT_FALSE(fs::exists(out / "relabel_report.json"));
  {
    // Task 1 of 2 running: the same task is refused, a whole run too, task 0 runs beside it.
    const JobLock task = JobLock::task(out, 1, 2, "task one");
    EXPECT_EQ(run_graspflow(fx.args(out) + " --task-index 1 --task-count 2", &err), 1);
    EXPECT_CONTAINS(err, "task 1 of 2 is already running: task one");
    EXPECT_EQ(run_graspflow(fx.args(out), &err), 1);
    EXPECT_CONTAINS(err, "is in use by");
    // Sorted: Bad_layout (0), Box (1), Can (2), Mug (3). Task 0 of 2 takes 0 and 2.
    ASSERT_EQ(run_graspflow(fx.args(out) + " --task-index 0 --task-count 2", &err), 0) << err;
  }
  const json t0 = read_json(out / "relabel_report-task-00000-of-00002.json");
  ASSERT_EQ(t0["files"].size(), 2u);
  EXPECT_EQ(t0["files"][0]["file"], "Bad_layout_1.h5");
  EXPECT_EQ(t0["files"][1]["file"], fx.can.file);
  EXPECT_TRUE(fs::exists(out / fx.can.file));
  EXPECT_FALSE(fs::exists(out / fx.box.file));
  ASSERT_EQ(run_graspflow(fx.args(out) + " --task-index 1 --task-count 2", &err), 0) << err;
  const json t1 = read_json(out / "relabel_report-task-00001-of-00002.json");
  ASSERT_EQ(t1["files"].size(), 2u);
  EXPECT_EQ(t1["files"][0]["file"], fx.box.file);
  EXPECT_EQ(t1["files"][0]["status"], "relabeled");
  EXPECT_EQ(t1["files"][1]["file"], fx.mug.file);
  // The tasks' union is the single run: it finds everything complete.
  ASSERT_EQ(run_graspflow(fx.args(out), &err), 0) << err;
  const json all = read_json(out / "relabel_report.json");
  EXPECT_EQ(all["totals"]["complete"], 2);
  EXPECT_EQ(all["totals"]["relabeled"], 0);

  // Usage errors and runs where nothing can be done exit 1.
  EXPECT_EQ(run_graspflow(fx.args(tmp / "o2") + " --task-index 0 --task-count 5", &err), 1);
  EXPECT_CONTAINS(err, "--task-count: 5 is larger than the 4 ACRONYM files");
  EXPECT_EQ(run_graspflow(fx.args(tmp / "o3") + " --task-index 2 --task-count 2", &err), 1);
  EXPECT_CONTAINS(err, "--task-index: 2 is not below --task-count 2");
  EXPECT_EQ(run_graspflow(fmt::format("label --acronym {} --out {} -q", fx.in.string(),
                                      (tmp / "o4").string()),
                          &err),
            1);
  EXPECT_CONTAINS(err, "needs --meshes");
  EXPECT_EQ(run_graspflow(fmt::format("label --acronym {} --meshes {} --out {} -q", fx.in.string(),
                                      fx.meshes.string(), fx.in.string()),
                          &err),
            1);
  // The library's words (the folder of the inputs), under the command's flag.
  EXPECT_CONTAINS(err, "--out: " + fx.in.string() + " is the folder of the ACRONYM files");
  fs::create_directories(tmp / "only_bad");
  fs::copy_file(fx.in / "Bad_layout_1.h5", tmp / "only_bad" / "Bad_layout_1.h5");
  EXPECT_EQ(run_graspflow(
                fmt::format("label --acronym {} --meshes {} --out {} -q",
                            (tmp / "only_bad").string(), fx.meshes.string(), (tmp / "o5").string()),
                &err),
            1);
  EXPECT_CONTAINS(err, "none of its 1 files could be relabeled");
  EXPECT_EQ(read_json(tmp / "o5" / "relabel_report.json")["totals"]["failed"], 1);
  // --help documents every new option.
  ASSERT_EQ(run_graspflow("label --help", &err, &stdout_text), 0);
  for (const char* option :
       {"--acronym", "--meshes", "--task-index", "--task-count", "--replace-quality"})
    EXPECT_CONTAINS(stdout_text, option);
}

TEST(AcronymRelabel, AnExistingMujocoGroupIsRefusedUnlessReplaced) {
  TempDir tmp;
  const Fixture fx(tmp.path());
  std::string err;
  ASSERT_EQ(run_graspflow(fx.args(tmp / "first"), &err), 0) << err;
  // The relabeled box as an input: it has a mujoco group already.
  fs::create_directories(tmp / "again");
  fs::copy_file(tmp / "first" / fx.box.file, tmp / "again" / fx.box.file);
  const std::string args =
      fmt::format("label --acronym {} --meshes {} --out {} -q", (tmp / "again").string(),
                  fx.meshes.string(), (tmp / "second").string());
  EXPECT_EQ(run_graspflow(args, &err), 1);
  const json refused = read_json(tmp / "second" / "relabel_report.json");
  EXPECT_CONTAINS(refused["files"][0]["reason"].get<std::string>(),
                  "already has a grasps/qualities/mujoco group; give --replace-quality")
      << refused.dump(1);
  EXPECT_FALSE(fs::exists(tmp / "second" / fx.box.file));
  ASSERT_EQ(run_graspflow(args + " --replace-quality", &err), 0) << err;
  // The same labels again, the flex group and the rest untouched.
  const fs::path replaced = tmp / "second" / fx.box.file;
  EXPECT_EQ(read_labels(replaced, {"mujoco", ""}).held,
            read_labels(tmp / "first" / fx.box.file, {"mujoco", ""}).held);
  EXPECT_EQ(digests_outside_ours(replaced), digests_outside_ours(fx.in / fx.box.file));
  // An output of that name that graspflow did not write is never overwritten.
  fs::create_directories(tmp / "third");
  fs::copy_file(fx.in / fx.box.file, tmp / "third" / fx.box.file);
  const std::string foreign = read_bytes(tmp / "third" / fx.box.file);
  ASSERT_EQ(run_graspflow(fx.args(tmp / "third"), &err), 0) << err;
  const json third = read_json(tmp / "third" / "relabel_report.json");
  EXPECT_CONTAINS(file_entry(third, fx.box.file)["reason"].get<std::string>(),
                  "was not written by graspflow label --acronym; refusing to overwrite it");
  EXPECT_EQ(read_bytes(tmp / "third" / fx.box.file), foreign);
}

// Issue 23, item 6: the mujoco group says under which label protocol it was labeled; a rerun
// takes an output of another protocol (or of none: protocol 1) as not its own and redoes it.
TEST(AcronymRelabel, AnOutputOfAnotherLabelProtocolIsRedone) {
  TempDir tmp;
  const Fixture fx(tmp.path());
  const fs::path out = tmp / "out";
  std::string err;
  ASSERT_EQ(run_graspflow(fx.args(out), &err), 0) << err;
  auto protocol_of = [](const fs::path& file) {
    const h5::File f = h5::File::open_read(file);
    return h5::attr_int(h5::group(f.root(), "grasps/qualities/mujoco"), "label_protocol");
  };
  EXPECT_EQ(protocol_of(out / fx.box.file), kLabelProtocolVersion);
  EXPECT_EQ(protocol_of(out / fx.can.file), kLabelProtocolVersion);
  // The box's group as one labeled before the protocol was recorded, the can's as a newer
  // graspflow's; their digests restamped, so the protocol is all that differs.
  auto restamp = [](const fs::path& file, std::optional<std::int64_t> protocol) {
    h5::File f = h5::File::open_write(file);
    const h5::Location q = h5::group(f.root(), "grasps/qualities/mujoco");
    if (protocol)
      h5::set_attr(q, "label_protocol", *protocol);
    else
      ASSERT_GE(H5Adelete(q.id, "label_protocol"), 0);
    h5::set_content_digests(q);
    f.close();
  };
  restamp(out / fx.box.file, std::nullopt);
  restamp(out / fx.can.file, kLabelProtocolVersion + 1);
  ASSERT_EQ(run_graspflow(fx.args(out), &err), 0) << err;
  const json rerun = read_json(out / "relabel_report.json");
  const std::string ours =
      fmt::format("this graspflow labels under protocol {}", kLabelProtocolVersion);
  const json& box = file_entry(rerun, fx.box.file);
  EXPECT_EQ(box["status"], "relabeled");
  EXPECT_CONTAINS(box["reason"].get<std::string>(),
                  "redone: it was labeled under label protocol 1");
  EXPECT_CONTAINS(box["reason"].get<std::string>(), ours);
  const json& can = file_entry(rerun, fx.can.file);
  EXPECT_EQ(can["status"], "relabeled");
  EXPECT_CONTAINS(can["reason"].get<std::string>(),
                  fmt::format("label protocol {}", kLabelProtocolVersion + 1));
  EXPECT_CONTAINS(can["reason"].get<std::string>(), ours);
  EXPECT_EQ(protocol_of(out / fx.box.file), kLabelProtocolVersion);
  EXPECT_EQ(protocol_of(out / fx.can.file), kLabelProtocolVersion);
  // Redone, they are complete.
  ASSERT_EQ(run_graspflow(fx.args(out), &err), 0) << err;
  const json again = read_json(out / "relabel_report.json");
  EXPECT_EQ(file_entry(again, fx.box.file)["status"], "complete");
  EXPECT_EQ(file_entry(again, fx.can.file)["status"], "complete");
}

TEST(AcronymRelabel, SlurmArrayOverTheFiles) {
  TempDir tmp;
  const Fixture fx(tmp.path());
  const fs::path out = tmp / "out";
  // A task owning a file that failed (missing mesh, bad layout) stays pending: a re-submission
  // retries it. Here each task has one good file and one bad file at first.
  const std::string args =
      fmt::format("slurm label --acronym {} --meshes {} --out {} --tasks 2 --cpus-per-task 2",
                  fx.in.string(), fx.meshes.string(), out.string());
  std::string err, stdout_text;
  ASSERT_EQ(run_graspflow(args + " --dry-run", &err, &stdout_text), 0) << err;
  EXPECT_CONTAINS(stdout_text, "4 ACRONYM files");
  EXPECT_CONTAINS(stdout_text, "2 of 2 tasks to run");
  const std::string script = read_bytes(out / "slurm" / "label.sbatch");
  EXPECT_CONTAINS(script, "#SBATCH --array=0-1");
  EXPECT_CONTAINS(script, "--task-count 2");
  EXPECT_CONTAINS(script, "SLURM_CPUS_PER_TASK");
  EXPECT_CONTAINS(script, "--acronym");
  ASSERT_TRUE(fs::exists(out / "slurm" / "report.sbatch"));
  // The array's tasks, run as Slurm would run them (the #SBATCH lines are comments to bash).
  for (int task : {0, 1}) {
    const std::string run =
        fmt::format("cd {} && SLURM_ARRAY_TASK_ID={} SLURM_CPUS_PER_TASK=1 bash {} > {} 2>&1",
                    tmp.path().string(), task, (out / "slurm" / "label.sbatch").string(),
                    (tmp / "task.log").string());
    ASSERT_EQ(std::system(run.c_str()), 0) << read_bytes(tmp / "task.log");
  }
  EXPECT_TRUE(fs::exists(out / fx.box.file));
  EXPECT_TRUE(fs::exists(out / fx.can.file));
  ASSERT_EQ(run_graspflow(args + " --dry-run", &err, &stdout_text), 0) << err;
  EXPECT_CONTAINS(stdout_text, "2 of 2 tasks to run");
  // Once the bad files are gone, re-submitting finds every task complete; the report job
  // lists all files.
  fs::rename(fx.in / "Bad_layout_1.h5", tmp / "Bad_layout_1.h5");
  fs::rename(fx.in / fx.mug.file, tmp / fx.mug.file);
  ASSERT_EQ(run_graspflow(args + " --dry-run", &err, &stdout_text), 0) << err;
  EXPECT_CONTAINS(stdout_text, "0 of 2 tasks to run");
  const std::string report =
      fmt::format("bash {} > {} 2>&1", (out / "slurm" / "report.sbatch").string(),
                  (tmp / "report.log").string());
  ASSERT_EQ(std::system(report.c_str()), 0) << read_bytes(tmp / "report.log");
  const json j = read_json(out / "relabel_report.json");
  EXPECT_EQ(j["files"].size(), 2u);
  EXPECT_EQ(j["totals"]["complete"], 2);
  EXPECT_EQ(j["totals"]["failed"], 0);
  EXPECT_EQ(j["totals"]["grasps_labeled"], 0);
  // More tasks than files: refused, nothing written.
  EXPECT_EQ(run_graspflow(fmt::format("slurm label --acronym {} --meshes {} --out {} --tasks 5 "
                                      "--dry-run",
                                      fx.in.string(), fx.meshes.string(), (tmp / "o2").string()),
                          &err),
            1);
  EXPECT_CONTAINS(err, "--tasks 5 is larger than the 2 ACRONYM files");
  EXPECT_FALSE(fs::exists(tmp / "o2"));
  // --help documents the new options.
  ASSERT_EQ(run_graspflow("slurm label --help", &err, &stdout_text), 0);
  for (const char* option : {"--acronym", "--meshes", "--out", "--replace-quality"})
    EXPECT_CONTAINS(stdout_text, option);
  ASSERT_EQ(run_graspflow("compare --help", &err, &stdout_text), 0);
  EXPECT_CONTAINS(stdout_text, "--acronym");
}

// Our own export relabeled with the plain shake test (configs/label.yaml, not label --acronym's
// default robust preset): the mujoco labels are the exported (flex-named) labels, and the
// outputs are the same bytes for any thread count.
TEST(AcronymRelabel, OurOwnExportRelabeledGivesItsLabelsForAnyThreadCount) {
  TempDir tmp;
  objects::ObjectModel box = objects::make_box_object("box_a", Vec3(0.05, 0.04, 0.06));
  box.category = "box";
  objects::ObjectModel can = objects::make_cylinder_object("can_a", 0.03, 0.1, 24);
  can.category = "cylinder";
  objects::write_object_set({box, can}, tmp / "objects");
  std::string err, out;
  ASSERT_EQ(run_graspflow(fmt::format("label --objects {} -n 24 --threads 1 -q --shards {}",
                                      (tmp / "objects").string(), (tmp / "shards").string()),
                          &err),
            0)
      << err;
  // export --acronym records the objects' absolute paths: --meshes is then not consulted.
  ASSERT_EQ(run_graspflow(fmt::format("export --acronym --shards {} --objects {} --out {}",
                                      (tmp / "shards").string(), (tmp / "objects").string(),
                                      (tmp / "acronym").string()),
                          &err),
            0)
      << err;
  for (int threads : {1, 2})
    ASSERT_EQ(run_graspflow(fmt::format("label --acronym {} --meshes {} --out {} -q --threads {} "
                                        "--config {}/configs/label.yaml",
                                        (tmp / "acronym").string(), (tmp / "shards").string(),
                                        (tmp / fmt::format("out{}", threads)).string(), threads,
                                        GRASPFLOW_SOURCE_DIR),
                            &err),
              0)
        << err;
  for (const char* name : {"box_a.h5", "can_a.h5"})
    EXPECT_EQ(read_bytes(tmp / "out1" / name), read_bytes(tmp / "out2" / name)) << name;
  ASSERT_EQ(run_graspflow(fmt::format("compare --acronym {} --json {}", (tmp / "out1").string(),
                                      (tmp / "cmp.json").string()),
                          &err, &out),
            0)
      << err;
  const json cmp = read_json(tmp / "cmp.json");
  EXPECT_EQ(cmp["pooled"]["n"], 48);
  EXPECT_EQ(cmp["pooled"]["agreement"], 1.0);
  EXPECT_EQ(cmp["pooled"]["confusion"]["a_held_b_dropped"], 0);
  EXPECT_EQ(cmp["pooled"]["confusion"]["a_dropped_b_held"], 0);
}

}  // namespace
}  // namespace graspflow::dataset
