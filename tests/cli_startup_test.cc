// graspflow without LibTorch (tools/graspflow/learn_commands.h): the binary does not link it,
// commands that run no learned model do not load it (nor OSMesa, when they render nothing), the
// learning commands hand over to graspflow-learn beside it, and a missing or wrong
// graspflow-learn is one clear error. What is loaded is read from the dynamic loader's own log
// (LD_DEBUG=libs), not from timings.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "graspflow/core/h5.h"
#include "graspflow/objects/grasp_io.h"
#include "test_support.h"

namespace graspflow {
namespace {

namespace fs = std::filesystem;
using testing::read_bytes;
using testing::TempDir;

const fs::path kGraspflow = GRASPFLOW_BIN;
const fs::path kLearn = kGraspflow.parent_path() / "graspflow-learn";

struct Outcome {
  int status = -1;
  std::string out, err;
};

// `bin ARGS` with the loader's log (every library it loads, dlopen included) on stderr, which
// the hand-over passes on to graspflow-learn.
Outcome run_logged(const fs::path& bin, const std::string& args) {
  TempDir log;
  const std::string cmd = fmt::format("LD_DEBUG=libs {} {} >{} 2>{}", bin.string(), args,
                                      (log / "out").string(), (log / "err").string());
  const int status = std::system(cmd.c_str());
  Outcome r;
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_bytes(log / "out");
  r.err = read_bytes(log / "err");
  return r;
}

// Whether the loader initialised a library whose file name starts with `library` (its log has
// "PID: calling init: /path/libX.so...").
bool loaded(const Outcome& r, const std::string& library) {
  std::istringstream lines(r.err);
  for (std::string line; std::getline(lines, line);) {
    const std::size_t at = line.find("calling init: ");
    if (at != std::string::npos &&
        fs::path(line.substr(at + 14)).filename().string().starts_with(library))
      return true;
  }
  return false;
}

// The process id of each program start in the loader's log ("PID: initialize program: ...").
std::vector<std::string> program_starts(const Outcome& r) {
  std::vector<std::string> pids;
  std::istringstream lines(r.err);
  for (std::string line; std::getline(lines, line);)
    if (line.find("initialize program: ") != std::string::npos)
      pids.push_back(line.substr(0, line.find(':')));
  return pids;
}

void write_one_grasp(const fs::path& file) {
  const Pose X = Pose::Identity();
  h5::File f = h5::File::create(file);
  objects::write_grasp_poses(f.root(), std::span<const Pose>(&X, 1));
  f.close();
}

std::string ldd(const fs::path& bin) {
  TempDir log;
  const int status =
      std::system(fmt::format("ldd {} >{} 2>&1", bin.string(), (log / "out").string()).c_str());
  EXPECT_EQ(status, 0) << read_bytes(log / "out");
  return read_bytes(log / "out");
}

TEST(Startup, GraspflowLinksNoLibTorch) {
  const std::string libraries = ldd(kGraspflow);
  EXPECT_NOT_CONTAINS(libraries, "libtorch");
  EXPECT_NOT_CONTAINS(libraries, "libc10");
  EXPECT_NOT_CONTAINS(libraries, "libOSMesa");  // opened by the first renderer
  // The control: the check sees LibTorch where it is linked.
  EXPECT_CONTAINS(ldd(kLearn), "libtorch_cpu");
}

TEST(Startup, CommandsWithoutModelsLoadNoLibTorch) {
  TempDir tmp;
  write_one_grasp(tmp / "grasps.h5");
  for (const std::string& args : std::vector<std::string>{
           "--help", "--version", "label --help", "verify --help", "config train", "config bench",
           "train stability --help", "evaluate vae --help", "bench --help", "perf stability --help",
           "sample --help", "refine --help", "verify --shards " + (tmp / "none").string(),
           "refine --grasps " + (tmp / "grasps.h5").string() +
               " --handover-point 0,0,0 --iterations 1 --out " + (tmp / "refined.h5").string()}) {
    const Outcome r = run_logged(kGraspflow, args);
    EXPECT_CONTAINS(r.err, "calling init: ") << args << ": the loader's log is missing";
    EXPECT_FALSE(loaded(r, "libtorch_cpu")) << args;
    EXPECT_FALSE(loaded(r, "libc10")) << args;
    EXPECT_FALSE(loaded(r, "libOSMesa")) << args;
    EXPECT_EQ(program_starts(r).size(), 1u) << args << ": handed over";
  }
  EXPECT_TRUE(fs::exists(tmp / "refined.h5"));
}

TEST(Startup, LearningCommandsRunInGraspflowLearn) {
  TempDir tmp;
  write_one_grasp(tmp / "grasps.h5");
  // Each fails in graspflow-learn (LibTorch loaded, its error message and exit status): the
  // model file is missing, or refine's 'stability' has no model.
  struct Case {
    std::string args, message;
  };
  for (const Case& c : {
           Case{"perf stability --model " + (tmp / "missing.pt").string(),
                "graspflow perf stability: error: "},
           Case{"refine --grasps " + (tmp / "grasps.h5").string() +
                    " --classifiers stability,execution --out " + (tmp / "refined.h5").string(),
                "'stability' needs --stability-model MODEL.pt"},
       }) {
    const Outcome r = run_logged(kGraspflow, c.args);
    EXPECT_EQ(r.status, 1) << c.args << "\n" << r.err.substr(r.err.size() - 2000);
    EXPECT_TRUE(loaded(r, "libtorch_cpu")) << c.args;
    EXPECT_CONTAINS(r.err, c.message) << c.args;
    // One hand-over, an exec: the same process started graspflow-learn.
    const std::vector<std::string> starts = program_starts(r);
    ASSERT_EQ(starts.size(), 2u) << c.args;
    EXPECT_EQ(starts[0], starts[1]) << c.args;
  }
  EXPECT_FALSE(fs::exists(tmp / "refined.h5"));
}

// A folder beside the build's graspflow (so a hard link works), removed with what it holds.
class LoneBinary : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (kGraspflow.parent_path() / "startup_test_XXXXXX").string();
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  // A link (a copy where links fail) of the build's graspflow as dir_/name.
  fs::path place(const std::string& name) {
    std::error_code ec;
    fs::create_hard_link(kGraspflow, dir_ / name, ec);
    if (ec) fs::copy_file(kGraspflow, dir_ / name);
    return dir_ / name;
  }
  fs::path dir_;
};

TEST_F(LoneBinary, WithoutGraspflowLearnALearningCommandNamesIt) {
  const fs::path bin = place("graspflow");
  Outcome r = run_logged(bin, "label --help");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_CONTAINS(r.out, "--shards");
  r = run_logged(bin, "perf stability --model model.pt");
  EXPECT_EQ(r.status, 1);
  EXPECT_CONTAINS(r.err, "graspflow perf stability: error: " + (dir_ / "graspflow-learn").string() +
                             ": No such file or directory: 'perf stability' needs LibTorch");
  EXPECT_FALSE(loaded(r, "libtorch_cpu"));
}

TEST_F(LoneBinary, AGraspflowInPlaceOfGraspflowLearnFailsInsteadOfLooping) {
  const fs::path bin = place("graspflow");
  place("graspflow-learn");
  const Outcome r = run_logged(bin, "perf stability --model model.pt");
  EXPECT_EQ(r.status, 1);
  EXPECT_CONTAINS(r.err, (dir_ / "graspflow-learn").string() +
                             ": started as the LibTorch build by " + bin.string());
  EXPECT_CONTAINS(r.err, "rebuild or reinstall " + (dir_ / "graspflow-learn").string());
  EXPECT_FALSE(loaded(r, "libtorch_cpu"));
}

}  // namespace
}  // namespace graspflow
