#include "graspflow/core/job_lock.h"

#include <fmt/format.h>

#include "graspflow/core/error.h"
#include "graspflow/core/progress.h"

namespace graspflow {
namespace {

namespace fs = std::filesystem;

fs::path locks_dir(const fs::path& dir) { return dir / "locks"; }
fs::path item_lock_path(const fs::path& dir, const std::string& name) {
  return locks_dir(dir) / (name + ".lock");
}

// The holders of the exclusive lock files in DIR/locks (tasks, items), "; "-separated.
std::string lock_dir_holders(const fs::path& dir) {
  std::string holders;
  std::error_code ec;
  if (!fs::is_directory(locks_dir(dir), ec)) return "";
  for (const auto& entry : fs::directory_iterator(locks_dir(dir), ec)) {
    if (entry.path().extension() != ".lock") continue;
    if (FileLock::try_acquire(entry.path(), LockMode::kShared)) continue;  // nobody holds it
    const std::string holder = lock_holder(entry.path());
    if (holders.find(holder) == std::string::npos)
      holders += (holders.empty() ? "" : "; ") + holder;
  }
  return holders;
}

[[noreturn]] void refuse(const fs::path& dir, const std::string& what,
                         const fs::path& lock_file = kDatasetLockFile) {
  fail(dir.string(),
       "is in use by {}; refusing to run '{}' into it at the same time (wait for that run to end, "
       "or stop it: its lock goes with it)",
       folder_users(dir, lock_file), what);
}

void create_locks_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(locks_dir(dir), ec);
  if (ec) fail(locks_dir(dir).string(), "cannot create the lock folder: {}", ec.message());
}

}  // namespace

std::string folder_users(const fs::path& dir, const fs::path& lock_file) {
  const fs::path folder = dir / lock_file;
  if (!fs::exists(folder)) return "";
  if (!FileLock::try_acquire(folder, LockMode::kShared)) return lock_holder(folder);
  if (FileLock::try_acquire(folder, LockMode::kExclusive)) return "";
  const std::string tasks = lock_dir_holders(dir);
  return tasks.empty() ? "a cluster task, merge or verify (shared)" : tasks;
}

JobLock::JobLock(fs::path dir, std::string what, FileLock folder, bool whole)
    : dir_(std::move(dir)), what_(std::move(what)), folder_(std::move(folder)), whole_(whole) {}

JobLock JobLock::whole_folder(const fs::path& dir, const std::string& what,
                              const fs::path& lock_file) {
  std::error_code ec;
  fs::create_directories((dir / lock_file).parent_path(), ec);
  if (ec) fail((dir / lock_file).parent_path().string(), "cannot create: {}", ec.message());
  std::optional<FileLock> lock = FileLock::try_acquire(dir / lock_file, LockMode::kExclusive);
  if (!lock) refuse(dir, what, lock_file);
  lock->record_holder(what);
  return JobLock(dir, what, std::move(*lock), true);
}

std::optional<JobLock> JobLock::try_shared(const fs::path& dir, const std::string& what,
                                           std::string* holder) {
  if (!fs::is_directory(dir)) fail(dir.string(), "no such folder");
  std::optional<FileLock> lock = FileLock::try_acquire(dir / kDatasetLockFile, LockMode::kShared);
  if (!lock) {
    if (holder) *holder = folder_users(dir);
    return std::nullopt;
  }
  return JobLock(dir, what, std::move(*lock), false);
}

JobLock JobLock::shared(const fs::path& dir, const std::string& what) {
  std::optional<JobLock> lock = try_shared(dir, what, nullptr);
  if (!lock) refuse(dir, what);
  return std::move(*lock);
}

JobLock JobLock::task(const fs::path& dir, int index, int count, const std::string& what) {
  JobLock lock = shared(dir, what);
  create_locks_dir(dir);
  const fs::path file = locks_dir(dir) / fmt::format("task-{:05}-of-{:05}.lock", index, count);
  std::optional<FileLock> task = FileLock::try_acquire(file, LockMode::kExclusive);
  if (!task)
    fail(dir.string(), "task {} of {} is already running: {}; refusing to run '{}' twice", index,
         count, lock_holder(file), what);
  task->record_holder(what);
  lock.task_ = std::move(task);
  return lock;
}

std::optional<FileLock> JobLock::lock_item(const std::string& name) const {
  if (whole_) return std::nullopt;
  std::string holder;
  if (std::optional<FileLock> lock = try_lock_item(name, &holder)) return lock;
  notice(what_, fmt::format("{} is being worked on by {}; waiting for it", name, holder));
  FileLock lock = FileLock::acquire(item_lock_path(dir_, name), LockMode::kExclusive);
  lock.record_holder(what_);
  return lock;
}

std::optional<FileLock> JobLock::try_lock_item(const std::string& name, std::string* holder) const {
  create_locks_dir(dir_);
  const fs::path file = item_lock_path(dir_, name);
  std::optional<FileLock> lock = FileLock::try_acquire(file, LockMode::kExclusive);
  if (!lock) {
    if (holder) *holder = lock_holder(file);
    return std::nullopt;
  }
  lock->record_holder(what_);
  return lock;
}

}  // namespace graspflow
