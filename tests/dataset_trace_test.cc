// Trial traces: what the recorder sees of a known grasp, the trace file and contact sheet, and
// graspflow label --trace as a user runs it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <numbers>

#include "graspflow/core/error.h"
#include "graspflow/core/h5.h"
#include "graspflow/dataset/trial_trace.h"
#include "graspflow/objects/grasp_frame.h"
#include "graspflow/objects/grasp_io.h"
#include "graspflow/objects/object_io.h"
#include "graspflow/objects/primitives.h"
#include "graspflow/render/trace_sheet.h"
#include "graspflow/sim/grasp_checks.h"
#include "graspflow/sim/labeler.h"
#include "sim_fixture.h"
#include "test_support.h"

namespace graspflow::dataset {
namespace {

using namespace graspflow::sim;  // the records and the physics that the files hold

using graspflow::testing::run_graspflow;
using graspflow::testing::TempDir;
namespace fs = std::filesystem;

// A box held top-down, traced.
struct TracedBox {
  TracedBox() { result = sim.label(X_OG, &recorder); }
  // Not a cube: a 50 mm cube turns about the closing axis under pitch and is dropped.
  objects::ObjectModel box = objects::make_box_object("box", Vec3(0.05, 0.04, 0.06));
  Pose X_OG = top_down_grasp(Vec3::Zero());
  GraspSim sim{box};
  TrialRecorder recorder;
  TrialResult result;
};

TEST(TrialTrace, RecordsABoxHeldBetweenThePads) {
  TracedBox run;
  const TrialTrace& trace = run.recorder.trace();
  ASSERT_EQ(run.result.outcome, Outcome::kHeld) << outcome_name(run.result.outcome);
  ASSERT_EQ(trace.steps(), static_cast<std::size_t>(run.result.steps));
  EXPECT_EQ(trace.phase.size(), trace.steps());
  EXPECT_EQ(trace.X_WO.size(), trace.steps());
  EXPECT_EQ(trace.contact_count.size(), trace.steps());
  EXPECT_NEAR(trace.finger_width_m(trace.steps() - 1), run.result.final_width_m, 1e-12);
  EXPECT_NEAR(trace.time_s.back(), run.result.sim_time_s, 1e-12);
  // Phases in order, motions numbered 0..2 in the motion phase only.
  for (std::size_t s = 1; s < trace.steps(); ++s) EXPECT_GE(trace.phase[s], trace.phase[s - 1]);
  EXPECT_EQ(trace.motion.front(), -1);
  EXPECT_EQ(trace.motion.back(), 2);
  // At the end of closing both pads squeeze with the grip force.
  const int closed = trace.last_step_of(TrialPhase::kClosing);
  ASSERT_GE(closed, 0);
  const double grip = run.sim.world.config().hand.grip_force_n;
  for (int pad = 0; pad < 2; ++pad)
    EXPECT_NEAR(trace.pad_normal_force_n[static_cast<std::size_t>(closed)][pad], grip, 0.05 * grip)
        << "pad " << pad;
  EXPECT_GT(trace.contact_count[static_cast<std::size_t>(closed)], 0);
  EXPECT_LT(trace.max_penetration_m(), 0.001);
  EXPECT_GT(trace.max_penetration_m(), 0.0);
  // Contacts are named hand geom / object part; the forces are the pads' sums.
  double left = 0;
  for (const TraceContact& c : trace.contacts) {
    EXPECT_EQ(c.object_part, run.box.parts[0].name);
    EXPECT_EQ(c.object_label, run.box.parts[0].label);
    EXPECT_TRUE(c.hand_geom == "left_pad" || c.hand_geom == "right_pad") << c.hand_geom;
    if (c.step == closed && c.hand_geom == "left_pad") left += c.normal_force_n;
  }
  EXPECT_NEAR(left, trace.pad_normal_force_n[static_cast<std::size_t>(closed)][0], 1e-9);
  // Held: the object in the hand barely moves over the shaking.
  EXPECT_LT((trace.X_GO(static_cast<std::size_t>(closed)).translation() -
             trace.X_GO(trace.steps() - 1).translation())
                .norm(),
            0.005);
}

TEST(TrialTrace, FileAndContactSheet) {
  TracedBox run;
  const TrialTrace& trace = run.recorder.trace();
  TempDir tmp;
  TraceMetadata meta;
  meta.grasp_index = 7;
  meta.object_name = "box";
  meta.result = run.result;
  meta.X_OG = run.X_OG;
  meta.motions = run.sim.test.config().motions;
  meta.config_yaml = "seed: 1\n";
  write_trial_trace(tmp / "trace.h5", trace, meta);
  {
    const h5::File file = h5::File::open_read(tmp / "trace.h5");
    const h5::Location root = file.root();
    EXPECT_EQ(h5::attr_string(root, "schema"), "graspflow.trace");
    EXPECT_EQ(h5::attr_int(root, "schema_version"), 1);
    EXPECT_EQ(h5::attr_int(root, "grasp_index"), 7);
    EXPECT_EQ(h5::attr_int(root, "label_protocol"), kLabelProtocolVersion);
    EXPECT_EQ(h5::attr_string(root, "outcome"), "held");
    EXPECT_TRUE(h5::has_attr(root, "X_OG"));
    EXPECT_TRUE(h5::has_attr(root, "mujoco_version"));
    const auto n = static_cast<hsize_t>(trace.steps());
    const auto k = static_cast<hsize_t>(trace.contacts.size());
    EXPECT_EQ(h5::dims(root, "steps/time_s"), std::vector<hsize_t>{n});
    EXPECT_EQ(h5::dims(root, "steps/X_GO"), (std::vector<hsize_t>{n, 4, 4}));
    EXPECT_EQ(h5::dims(root, "steps/pad_normal_force_n"), (std::vector<hsize_t>{n, 2}));
    EXPECT_EQ(h5::dims(root, "contacts/normal"), (std::vector<hsize_t>{k, 3}));
    EXPECT_EQ(h5::read_strings(root, "contacts/hand_geom").size(), k);
    const std::vector<double> width = h5::read<double>(root, "steps/finger_width_m");
    EXPECT_NEAR(width.back(), run.result.final_width_m, 1e-12);
  }
  // 8 frames: start, closing, closed, settled, three motion peaks, end.
  const std::vector<render::SheetFrame> frames = render::trace_sheet_frames(trace, meta.motions);
  ASSERT_EQ(frames.size(), 8u);
  EXPECT_EQ(frames.front().step, 0);
  EXPECT_EQ(frames.back().step, run.result.steps - 1);
  render::TraceSheetOptions options;
  options.frame_width = 160;
  options.frame_height = 120;
  const render::Image sheet =
      render::render_trace_sheet(run.box, trace, run.X_OG, run.result, meta.motions, options);
  EXPECT_EQ(sheet.width, 4 * 160);
  EXPECT_EQ(sheet.height, 2 * 120);
}

void write_box_set_and_poses(const fs::path& dir, int count) {
  objects::ObjectModel box = objects::make_box_object("box_a", Vec3(0.05, 0.04, 0.06));
  box.category = "box";
  objects::write_object_set({box}, dir / "objects");
  std::vector<Pose> poses;
  for (int i = 0; i < count; ++i) poses.push_back(top_down_grasp(Vec3(0.002 * i, 0, 0)));
  h5::File file = h5::File::create(dir / "poses.h5");
  objects::write_grasp_poses(file.root(), poses);
  file.close();
}

TEST(LabelTrace, WritesTraceAndSheet) {
  TempDir tmp;
  write_box_set_and_poses(tmp.path(), 10);
  std::string err, out;
  ASSERT_EQ(run_graspflow(fmt::format("label --objects {} --object box_a --poses {} --out {} "
                                      "--trace 0 3 --trace-dir {} -q",
                                      (tmp / "objects").string(), (tmp / "poses.h5").string(),
                                      (tmp / "labels.h5").string(), (tmp / "traces").string()),
                          &err, &out),
            0)
      << err;
  EXPECT_CONTAINS(out, "trace 0: held;");
  EXPECT_CONTAINS(out, "trace 3: ");
  EXPECT_CONTAINS(out, "max penetration");
  for (const char* name : {"trace-0.h5", "trace-0.png", "trace-3.h5", "trace-3.png"})
    EXPECT_TRUE(fs::exists(tmp / "traces" / name)) << name;
  // The traces and the labels file (a shard) say under which label protocol they were made.
  for (const fs::path& file : {tmp / "labels.h5", tmp / "traces" / "trace-0.h5"}) {
    const h5::File h5file = h5::File::open_read(file);
    EXPECT_EQ(h5::attr_int(h5file.root(), "label_protocol"), kLabelProtocolVersion) << file;
  }
  const render::Image sheet = render::read_png(tmp / "traces" / "trace-0.png");
  EXPECT_EQ(sheet.width, 4 * 320);
  EXPECT_EQ(sheet.height, 2 * 240);
  // The file as Python users read it.
  const std::string script = fmt::format(
      "import h5py, sys\n"
      "f = h5py.File('{}', 'r')\n"
      "assert f.attrs['schema'] == 'graspflow.trace', f.attrs['schema']\n"
      "assert f.attrs['outcome'] == 'held'\n"
      "for d in ['time_s', 'phase', 'motion', 'finger_opening_m', 'finger_force_n',\n"
      "          'pad_normal_force_n', 'X_WG', 'X_WO', 'X_GO']:\n"
      "    assert 'steps/' + d in f, d\n"
      "for d in ['step', 'geom', 'hand_geom', 'object_part', 'object_label', 'penetration_m',\n"
      "          'normal_force_n', 'normal', 'position_m']:\n"
      "    assert 'contacts/' + d in f, d\n"
      "assert f['steps/X_GO'].shape[1:] == (4, 4)\n"
      "assert f.attrs['X_OG'].shape == (4, 4)\n",
      (tmp / "traces" / "trace-0.h5").string());
  std::ofstream(tmp / "check.py") << script;
  EXPECT_EQ(std::system(("/usr/bin/python3 " + (tmp / "check.py").string()).c_str()), 0);
}

TEST(LabelTrace, IndexOutOfRangeIsOneClearError) {
  TempDir tmp;
  write_box_set_and_poses(tmp.path(), 10);
  std::string err;
  EXPECT_EQ(run_graspflow(fmt::format("label --objects {} --object box_a --poses {} --out {} "
                                      "--trace 99 -q",
                                      (tmp / "objects").string(), (tmp / "poses.h5").string(),
                                      (tmp / "labels.h5").string()),
                          &err),
            1);
  EXPECT_CONTAINS(err, "pose index 99 is out of range");
  EXPECT_CONTAINS(err, "holds 10 poses");
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << "one line: " << err;
  EXPECT_FALSE(fs::exists(tmp / "labels.h5"));
  // Traces are of given poses.
  EXPECT_EQ(run_graspflow(fmt::format("label --objects {} --shards {} --trace 0 -q",
                                      (tmp / "objects").string(), (tmp / "shards").string()),
                          &err),
            1);
  EXPECT_CONTAINS(err, "--trace: needs --poses FILE");
  EXPECT_FALSE(fs::exists(tmp / "shards"));
}

}  // namespace
}  // namespace graspflow::dataset
