#include "graspflow/core/resumable_job.h"

#include <fmt/format.h>

#include <algorithm>

#include "graspflow/core/atomic_file.h"
#include "graspflow/core/error.h"

namespace graspflow {
namespace {

namespace fs = std::filesystem;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Step 1: the arguments first, then the locks.
JobLock take_locks(const JobOptions& o) {
  if (o.task_count < 1 || o.task_index < 0 || o.task_index >= o.task_count)
    fail("task_index", "{} is not in [0, {}) (the number of tasks)", o.task_index, o.task_count);
  if (static_cast<std::size_t>(o.task_count) > o.item_count)
    fail("task_count", "{} is larger than {}: use at most {} tasks", o.task_count, o.items,
         o.item_count);
  require_writable_dir(o.dir, true);
  if (o.task_count == 1) return JobLock::whole_folder(o.dir, o.what, o.lock_file);
  return JobLock::task(o.dir, o.task_index, o.task_count, o.what);
}

}  // namespace

ResumableJob::ResumableJob(JobOptions options)
    : options_(std::move(options)),
      lock_(take_locks(options_)),
      start_(std::chrono::steady_clock::now()) {
  remove_temporaries();
}

ResumableJob::~ResumableJob() {
  try {
    remove_temporaries();
  } catch (...) {  // a destructor does not throw; the next run tries again
  }
}

std::vector<std::size_t> ResumableJob::items() const {
  std::vector<std::size_t> mine;
  for (std::size_t i = static_cast<std::size_t>(options_.task_index); i < options_.item_count;
       i += static_cast<std::size_t>(options_.task_count))
    mine.push_back(i);
  return mine;
}

void ResumableJob::remove_temporaries() const {
  // Only a run owning the whole folder: a cluster task's neighbours may be writing theirs.
  if (!lock_.owns_whole_folder()) return;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(options_.dir, ec))
    if (entry.path().filename().string().find(".tmp.") != std::string::npos)
      fs::remove_all(entry.path(), ec);
}

std::size_t JobOutcome::count(ItemState::Kind kind) const {
  return static_cast<std::size_t>(std::count_if(
      items.begin(), items.end(), [&](const Item& i) { return i.state.kind == kind; }));
}

JobOutcome ResumableJob::plan(const JobSteps& steps) const {
  JobOutcome outcome;
  for (std::size_t item : items()) outcome.items.push_back({item, steps.check(item)});
  return outcome;
}

JobOutcome ResumableJob::run(const JobSteps& steps) {
  JobOutcome outcome = plan(steps);
  std::vector<JobOutcome::Item*> to_do;
  std::uint64_t total = 0;
  for (JobOutcome::Item& item : outcome.items)
    if (item.state.kind == ItemState::kToDo) {
      to_do.push_back(&item);
      total += steps.work(item.index);
    }
  Progress progress(options_.progress_label, total, options_.progress);
  if (steps.run_all) {
    if (!lock_.owns_whole_folder())
      fail(options_.dir.string(), "'{}' does its items all at once: it cannot be a cluster task",
           options_.what);
    std::vector<std::size_t> indices;
    for (const JobOutcome::Item* item : to_do) indices.push_back(item->index);
    if (!indices.empty()) steps.run_all(indices, progress);
  } else {
    for (std::size_t k = 0; k < to_do.size(); ++k) {
      JobOutcome::Item& item = *to_do[k];
      const std::string name = options_.item_name(item.index);
      progress.set_label(
          fmt::format("{} {}/{} {}", options_.progress_label, k + 1, to_do.size(), name));
      const std::optional<FileLock> item_lock = lock_.lock_item(name);
      if (item_lock) {  // a cluster task: another may have done it, or damaged it, meanwhile
        item.state = steps.check(item.index);
        if (item.state.kind == ItemState::kComplete) progress.add(steps.work(item.index));
        if (item.state.kind != ItemState::kToDo) continue;
      }
      steps.run(item.index, item.state.reason, progress);
    }
  }
  progress.finish();
  return outcome;
}

double ResumableJob::elapsed_s() const { return seconds_since(start_); }

void ResumableJob::write_report(const std::string& name, const std::string& text) const {
  write_file_atomically(options_.dir / name, text);
}

}  // namespace graspflow
