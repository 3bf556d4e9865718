// The resumable-job mechanism (core/resumable_job.h) on a job of its own: item i's output
// DIR/item-i.txt holds "item i", written atomically. Labeling, relabeling and mesh import are
// such jobs; their own kill and resume tests drive the graspflow tool.
#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <vector>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/resumable_job.h"
#include "test_support.h"

namespace graspflow {
namespace {

namespace fs = std::filesystem;
using testing::read_bytes;
using testing::TempDir;

constexpr std::size_t kItems = 6;

fs::path output(const fs::path& dir, std::size_t i) { return dir / fmt::format("item-{}.txt", i); }

JobOptions toy_options(const fs::path& dir, int task_index = 0, int task_count = 1) {
  JobOptions o;
  o.dir = dir;
  o.what = "toy job";
  o.task_index = task_index;
  o.task_count = task_count;
  o.item_count = kItems;
  o.items = fmt::format("the {} toys", kItems);
  o.item_name = [](std::size_t i) { return fmt::format("item-{}", i); };
  o.progress_label = "toy";
  o.progress = false;
  return o;
}

// The toy's steps; `runs` counts how often each item was done.
JobSteps toy_steps(const fs::path& dir, std::vector<int>& runs) {
  JobSteps steps;
  steps.check = [dir](std::size_t i) {
    if (!fs::exists(output(dir, i))) return ItemState::to_do();
    if (read_bytes(output(dir, i)) == fmt::format("item {}", i)) return ItemState::complete();
    return ItemState::to_do("damaged");
  };
  steps.run = [dir, &runs](std::size_t i, const std::string&, Progress& progress) {
    write_file_atomically(output(dir, i), fmt::format("item {}", i));
    ++runs[i];
    progress.add();
  };
  return steps;
}

std::vector<std::size_t> items_in(const JobOutcome& outcome, ItemState::Kind kind) {
  std::vector<std::size_t> items;
  for (const JobOutcome::Item& item : outcome.items)
    if (item.state.kind == kind) items.push_back(item.index);
  return items;
}

bool has_temporary(const fs::path& dir) {
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().filename().string().find(".tmp.") != std::string::npos) return true;
  return false;
}

// A run killed (SIGKILL) while it writes item 3 loses only that item: items 0-2 are whole, the
// half-written output is a temporary file; the rerun does 3-5 only and removes the temporary.
TEST(ResumableJob, AKilledRunLosesOnlyTheItemItWasDoingAndTheRerunDoesTheRest) {
  TempDir tmp;
  const fs::path dir = tmp / "out";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::vector<int> runs(kItems);
    JobSteps steps = toy_steps(dir, runs);
    const auto whole_run = steps.run;
    steps.run = [&](std::size_t i, const std::string& why, Progress& progress) {
      if (i == 3) {
        AtomicOutput out(output(dir, 3));
        std::ofstream(out.temp_path()) << "ite";  // half of it
        ::raise(SIGKILL);
      }
      whole_run(i, why, progress);
    };
    ResumableJob job(toy_options(dir));
    job.run(steps);
    ::_exit(0);  // not reached
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << status;
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_EQ(read_bytes(output(dir, i)), fmt::format("item {}", i));
  EXPECT_FALSE(fs::exists(output(dir, 3)));
  EXPECT_TRUE(has_temporary(dir));

  std::vector<int> runs(kItems);
  JobOutcome outcome;
  {
    ResumableJob job(toy_options(dir));  // the kill released the folder's lock
    EXPECT_FALSE(has_temporary(dir)) << "a run owning the folder removes what killed runs left";
    outcome = job.run(toy_steps(dir, runs));
  }
  EXPECT_EQ(items_in(outcome, ItemState::kComplete), (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_EQ(items_in(outcome, ItemState::kToDo), (std::vector<std::size_t>{3, 4, 5}));
  EXPECT_EQ(runs, (std::vector<int>{0, 0, 0, 1, 1, 1}));
  for (std::size_t i = 0; i < kItems; ++i)
    EXPECT_EQ(read_bytes(output(dir, i)), fmt::format("item {}", i));

  // A damaged output is redone, with the check's reason; nothing else is.
  std::ofstream(output(dir, 4)) << "item 4 but damaged";
  std::vector<int> again(kItems);
  const JobOutcome repaired = ResumableJob(toy_options(dir)).run(toy_steps(dir, again));
  EXPECT_EQ(again, (std::vector<int>{0, 0, 0, 0, 1, 0}));
  EXPECT_EQ(repaired.items[4].state.reason, "damaged");
}

TEST(ResumableJob, ClusterTasksSplitTheItemsAndNeverRunOneTwice) {
  TempDir tmp;
  const fs::path dir = tmp / "out";
  std::vector<int> runs(kItems);
  {
    ResumableJob task0(toy_options(dir, 0, 2));
    EXPECT_EQ(task0.items(), (std::vector<std::size_t>{0, 2, 4}));
    // The same task twice is refused; the other task runs beside it.
    EXPECT_THROW_MESSAGE(ResumableJob(toy_options(dir, 0, 2)), "task 0 of 2 is already running");
    ResumableJob task1(toy_options(dir, 1, 2));
    EXPECT_EQ(task1.items(), (std::vector<std::size_t>{1, 3, 5}));
    // A run owning the whole folder is refused while tasks share it.
    EXPECT_THROW_MESSAGE(ResumableJob(toy_options(dir)), "is in use by");

    // Item 2 is done by a task of an overlapping array after task 0 checked it: under its lock
    // task 0 checks again, finds it complete and does not run it.
    JobSteps steps = toy_steps(dir, runs);
    const auto plain_check = steps.check;
    int checks_of_2 = 0;
    steps.check = [&](std::size_t i) {
      if (i == 2 && ++checks_of_2 == 2) write_file_atomically(output(dir, 2), "item 2");
      return plain_check(i);
    };
    const JobOutcome outcome = task0.run(steps);
    EXPECT_EQ(checks_of_2, 2);
    EXPECT_EQ(items_in(outcome, ItemState::kToDo), (std::vector<std::size_t>{0, 4}));
    EXPECT_EQ(items_in(outcome, ItemState::kComplete), (std::vector<std::size_t>{2}));
    EXPECT_EQ(task1.run(toy_steps(dir, runs)).count(ItemState::kToDo), 3u);
    EXPECT_FALSE(task0.lock().owns_whole_folder());
  }
  EXPECT_EQ(runs, (std::vector<int>{1, 1, 0, 1, 1, 1}));
  for (std::size_t i = 0; i < kItems; ++i)
    EXPECT_EQ(read_bytes(output(dir, i)), fmt::format("item {}", i));
}

TEST(ResumableJob, ARefusedItemIsNotRunAndSaysWhy) {
  TempDir tmp;
  const fs::path dir = tmp / "out";
  std::vector<int> runs(kItems);
  JobSteps steps = toy_steps(dir, runs);
  steps.check = [](std::size_t i) {
    return i == 1 ? ItemState::refused("not ours") : ItemState::to_do();
  };
  const JobOutcome outcome = ResumableJob(toy_options(dir)).run(steps);
  EXPECT_EQ(items_in(outcome, ItemState::kRefused), (std::vector<std::size_t>{1}));
  EXPECT_EQ(outcome.items[1].state.reason, "not ours");
  EXPECT_EQ(runs, (std::vector<int>{1, 0, 1, 1, 1, 1}));
}

TEST(ResumableJob, ItsArgumentsAreCheckedBeforeAnythingIsWritten) {
  TempDir tmp;
  const fs::path dir = tmp / "out";
  EXPECT_THROW_MESSAGE(ResumableJob(toy_options(dir, 2, 2)), "task_index: 2 is not in [0, 2)");
  EXPECT_THROW_MESSAGE(ResumableJob(toy_options(dir, 0, 7)),
                       "task_count: 7 is larger than the 6 toys: use at most 6 tasks");
  EXPECT_FALSE(fs::exists(dir));
  // A job that does its items all at once cannot be split into cluster tasks.
  std::vector<int> runs(kItems);
  JobSteps steps = toy_steps(dir, runs);
  steps.run_all = [](const std::vector<std::size_t>&, Progress&) {};
  ResumableJob task(toy_options(dir, 0, 2));
  EXPECT_THROW_MESSAGE(task.run(steps), "cannot be a cluster task");
}

// run_all gets exactly the items to do; the report is written atomically.
TEST(ResumableJob, AllAtOnceGetsTheItemsToDoAndTheReportAppearsWhole) {
  TempDir tmp;
  const fs::path dir = tmp / "out";
  fs::create_directories(dir);
  std::ofstream(output(dir, 2)) << "item 2";
  std::vector<int> runs(kItems);
  JobSteps steps = toy_steps(dir, runs);
  std::vector<std::size_t> given;
  steps.run_all = [&](const std::vector<std::size_t>& items, Progress& progress) {
    given = items;
    progress.add(items.size());
  };
  ResumableJob job(toy_options(dir));
  job.run(steps);
  EXPECT_EQ(given, (std::vector<std::size_t>{0, 1, 3, 4, 5}));
  job.write_report("report.json", "{}\n");
  EXPECT_EQ(read_bytes(dir / "report.json"), "{}\n");
  EXPECT_FALSE(has_temporary(dir));
}

}  // namespace
}  // namespace graspflow
