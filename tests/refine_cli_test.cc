// End-to-end tests of `graspflow refine`: exit status, output file, no partial output.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "graspflow/core/h5.h"
#include "graspflow/core/rng.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/primitives.h"
#include "test_support.h"

namespace graspflow {
namespace {

namespace fs = std::filesystem;

class RefineCli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::vector<Pose> X;
    Rng rng(5, {0});
    for (int i = 0; i < 20; ++i) {
      Pose g = Pose::Identity();
      g.linear() = rng.rotation().toRotationMatrix();
      g.translation() = Vec3(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(0, 0.1));
      X.push_back(g);
    }
    write(dir_ / "in.h5", X, false);
    write(dir_ / "nan.h5", X, true);
  }

  static void write(const fs::path& p, const std::vector<Pose>& X, bool nan) {
    std::vector<double> data;
    for (const Pose& g : X) {
      const auto m = to_row_major(g);
      data.insert(data.end(), m.begin(), m.end());
    }
    if (nan) data[16 * 3 + 5] = std::nan("");
    h5::File f = h5::File::create(p);
    h5::write<double>(f.root(), "transforms", data, {X.size(), 4, 4});
    f.close();
  }

  int run(const std::string& args) {
    const std::string cmd = std::string(GRASPFLOW_BIN) + " refine " + args + " > " +
                            (dir_ / "log.txt").string() + " 2>&1";
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string log() const { return testing::read_bytes(dir_ / "log.txt"); }
  std::string in() const { return (dir_ / "in.h5").string(); }
  fs::path out(const std::string& name) const { return dir_ / name; }
  testing::TempDir dir_;
};

TEST_F(RefineCli, WritesTheRefinedGraspsScoresAndCompute) {
  ASSERT_EQ(run("--grasps " + in() +
                " --handover-point 0.05,0,0 --classifiers execution,handover"
                " --method kl --iterations 3 --seed 1 --threads 2 --out " +
                out("kl.h5").string()),
            0);
  EXPECT_EQ(objects::read_grasp_poses(out("kl.h5")).size(), 20u);
  const h5::File f = h5::File::open_read(out("kl.h5"));
  std::vector<hsize_t> shape;
  h5::read<double>(f.root(), "scores", &shape);
  EXPECT_EQ(shape, (std::vector<hsize_t>{20, 4}));
  EXPECT_EQ(h5::attr_int(f.root(), "gradient_evaluations"), 20 * 3);
  EXPECT_EQ(h5::attr_int(f.root(), "all_unreachable_initial"), 0);
  EXPECT_EQ(h5::attr_string(f.root(), "method"), "kl");
  // MH with the flow's evaluation budget.
  ASSERT_EQ(run("--grasps " + in() +
                " --handover-point 0.05,0,0 --method mh --iterations 1000"
                " --budget-from " +
                out("kl.h5").string() + " --budget-by evaluations --out " + out("mh.h5").string()),
            0);
  const h5::File m = h5::File::open_read(out("mh.h5"));
  EXPECT_EQ(h5::attr_int(m.root(), "value_evaluations"), 20 * 4);
  EXPECT_EQ(h5::attr_string(m.root(), "stop_reason"), "evaluation budget");
}

TEST_F(RefineCli, BadInputFailsWithoutOutput) {
  const std::string base =
      " --handover-point 0.05,0,0 --iterations 2 --out " + out("x.h5").string();
  EXPECT_NE(run("--grasps " + (dir_ / "nan.h5").string() + base), 0);
  EXPECT_NE(run("--grasps " + in() + " --method langevin" + base), 0);
  EXPECT_NE(run("--grasps " + in() + " --classifiers execution,stability" + base), 0);
  EXPECT_NE(run("--grasps " + in() + " --iterations 0 --out " + out("x.h5").string()), 0);
  EXPECT_NE(run("--grasps " + in() + " --classifiers handover --iterations 2 --out " +
                out("x.h5").string()),  // no object, no handover point
            0);
  std::ofstream(dir_ / "zero.yaml") << "flow:\n  eta_rot: 0\n";
  EXPECT_NE(run("--grasps " + in() + " --config " + (dir_ / "zero.yaml").string() + base), 0);
  EXPECT_FALSE(fs::exists(out("x.h5")));
  for (const auto& e : fs::directory_iterator(dir_.path()))
    EXPECT_NOT_CONTAINS(e.path().string(), ".tmp.");
}

TEST_F(RefineCli, SeedsOutsideSixtyFourBitsAreRefusedNotWrappedOrClamped) {
  const std::string base = "--grasps " + in() +
                           " --handover-point 0.05,0,0 --method kl --iterations 1 --out " +
                           out("seed.h5").string();
  // -1 used to become 2^64-1, 2^64 to be clamped to it: both are refused with exit status 1.
  EXPECT_EQ(run(base + " --seed -1"), 1);
  EXPECT_CONTAINS(log(), "--seed: '-1' is not an integer from 0 to 18446744073709551615");
  EXPECT_EQ(run(base + " --seed 18446744073709551616"), 1);
  EXPECT_CONTAINS(log(), "18446744073709551616 is not an integer from 0 to");
  EXPECT_EQ(run(base + " --seed 0x10"), 1);  // not read as hexadecimal
  EXPECT_FALSE(fs::exists(out("seed.h5")));
  ASSERT_EQ(run(base + " --seed 18446744073709551615"), 0) << log();
  EXPECT_EQ(h5::attr_int(h5::File::open_read(out("seed.h5")).root(), "gradient_evaluations"), 20);
}

TEST_F(RefineCli, AllUnreachableBasePoseWarnsAndSaysSoInTheOutput) {
  std::ofstream(dir_ / "far.yaml") << "execution:\n  object_position_in_base_m: [3, 0, 0]\n";
  ASSERT_EQ(run("--grasps " + in() + " --handover-point 0.05,0,0 --iterations 2 --config " +
                (dir_ / "far.yaml").string() + " --out " + out("far.h5").string()),
            0);
  EXPECT_CONTAINS(testing::read_bytes(dir_ / "log.txt"), "all 20 initial grasps are unreachable");
  const h5::File f = h5::File::open_read(out("far.h5"));
  EXPECT_EQ(h5::attr_int(f.root(), "all_unreachable_initial"), 1);
}

// The object as label, sample, render and observe name it (--objects DIR --object NAME); the old
// single path (--object DIR/NAME) still runs for this release, with a notice, to the same result.
TEST_F(RefineCli, TakesTheObjectAsTheOtherCommandsDoAndTheOldPathWithANotice) {
  objects::ObjectModel box = objects::make_box_object("box_a", Vec3(0.05, 0.04, 0.06));
  box.category = "box";
  objects::ObjectModel can = objects::make_cylinder_object("can_a", 0.03, 0.1, 24);
  can.category = "cylinder";
  const fs::path set = dir_ / "objs";
  objects::write_object_set({box, can}, set);
  // The handover classifier takes the centroid of the object's part "body" (so it needs the
  // object: no --handover-point here).
  std::ofstream(dir_ / "body.yaml") << "handover:\n  part: body\n";
  const std::string base = "--grasps " + in() + " --classifiers execution,handover --config " +
                           (dir_ / "body.yaml").string() + " --iterations 2 --seed 3 --out ";
  const std::string notice = "'--object PATH' is deprecated";

  ASSERT_EQ(run(base + out("new.h5").string() + " --objects " + set.string() + " --object box_a"),
            0)
      << log();
  EXPECT_NOT_CONTAINS(log(), notice);
  ASSERT_EQ(run(base + out("old.h5").string() + " --object " + (set / "box_a").string()), 0)
      << log();
  EXPECT_CONTAINS(log(), "graspflow refine: " + notice +
                             " (it goes in the next release): use --objects DIR --object NAME or "
                             "--mesh FILE");
  const std::vector<Pose> refined = objects::read_grasp_poses(out("new.h5"));
  ASSERT_EQ(refined.size(), 20u);
  const std::vector<Pose> old = objects::read_grasp_poses(out("old.h5"));
  ASSERT_EQ(old.size(), refined.size());
  for (std::size_t i = 0; i < refined.size(); ++i)
    EXPECT_EQ(old[i].matrix(), refined[i].matrix()) << i;  // the same object, the same result

  // A set of two objects needs the name; an unknown name or a bare name without the set fails,
  // naming the option; none writes an output.
  EXPECT_EQ(run(base + out("x.h5").string() + " --objects " + set.string()), 1);
  EXPECT_CONTAINS(log(), "--object: the set " + set.string() + " holds 2 objects");
  EXPECT_EQ(run(base + out("x.h5").string() + " --objects " + set.string() + " --object mug"), 1);
  EXPECT_CONTAINS(log(), "--object: no object named 'mug'");
  EXPECT_EQ(run(base + out("x.h5").string() + " --object box_a"), 1);
  EXPECT_CONTAINS(log(), "--object: 'box_a' is not a path, and no --objects DIR holds it");
  EXPECT_FALSE(fs::exists(out("x.h5")));
}

}  // namespace
}  // namespace graspflow
