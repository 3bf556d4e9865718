#include "graspflow/sim/dataset_lock.h"

#include <fmt/format.h>

#include <regex>

#include "graspflow/core/error.h"
#include "graspflow/core/progress.h"

namespace graspflow::sim {
namespace {

namespace fs = std::filesystem;

fs::path folder_lock_path(const fs::path& dir) { return dir / "dataset.lock"; }
fs::path locks_dir(const fs::path& dir) { return dir / "locks"; }
fs::path shard_lock_path(const fs::path& dir, std::int64_t index) {
  return locks_dir(dir) / fmt::format("shard-{:05}.lock", index);
}

// The holders of the exclusive lock files in DIR/locks (tasks, shards), "; "-separated.
std::string lock_dir_holders(const fs::path& dir) {
  static const std::regex name(R"((task|shard)-.*\.lock)");
  std::string holders;
  std::error_code ec;
  if (!fs::is_directory(locks_dir(dir), ec)) return "";
  for (const auto& entry : fs::directory_iterator(locks_dir(dir), ec)) {
    if (!std::regex_match(entry.path().filename().string(), name)) continue;
    if (FileLock::try_acquire(entry.path(), LockMode::kShared)) continue;  // nobody holds it
    const std::string holder = lock_holder(entry.path());
    if (holders.find(holder) == std::string::npos)
      holders += (holders.empty() ? "" : "; ") + holder;
  }
  return holders;
}

[[noreturn]] void refuse(const fs::path& dir, const std::string& what) {
  fail(dir.string(),
       "is in use by {}; refusing to run '{}' into it at the same time (wait for that run to end, "
       "or stop it: its lock goes with it)",
       dataset_folder_users(dir), what);
}

void create_locks_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(locks_dir(dir), ec);
  if (ec) fail(locks_dir(dir).string(), "cannot create the lock folder: {}", ec.message());
}

}  // namespace

std::string dataset_folder_users(const fs::path& dir) {
  const fs::path folder = folder_lock_path(dir);
  if (!fs::exists(folder)) return "";
  if (!FileLock::try_acquire(folder, LockMode::kShared)) return lock_holder(folder);
  if (FileLock::try_acquire(folder, LockMode::kExclusive)) return "";
  const std::string tasks = lock_dir_holders(dir);
  return tasks.empty() ? "a cluster task, merge or verify (shared)" : tasks;
}

DatasetLock::DatasetLock(fs::path dir, std::string what, FileLock folder, bool whole)
    : dir_(std::move(dir)), what_(std::move(what)), folder_(std::move(folder)), whole_(whole) {}

DatasetLock DatasetLock::whole_folder(const fs::path& dir, const std::string& what) {
  std::optional<FileLock> lock = FileLock::try_acquire(folder_lock_path(dir), LockMode::kExclusive);
  if (!lock) refuse(dir, what);
  lock->record_holder(what);
  return DatasetLock(dir, what, std::move(*lock), true);
}

std::optional<DatasetLock> DatasetLock::try_shared(const fs::path& dir, const std::string& what,
                                                   std::string* holder) {
  if (!fs::is_directory(dir)) fail(dir.string(), "no such folder");
  std::optional<FileLock> lock = FileLock::try_acquire(folder_lock_path(dir), LockMode::kShared);
  if (!lock) {
    if (holder) *holder = dataset_folder_users(dir);
    return std::nullopt;
  }
  return DatasetLock(dir, what, std::move(*lock), false);
}

DatasetLock DatasetLock::shared(const fs::path& dir, const std::string& what) {
  std::optional<DatasetLock> lock = try_shared(dir, what, nullptr);
  if (!lock) refuse(dir, what);
  return std::move(*lock);
}

DatasetLock DatasetLock::task(const fs::path& dir, int index, int count, const std::string& what) {
  DatasetLock lock = shared(dir, what);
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

std::optional<FileLock> DatasetLock::lock_shard(std::int64_t index) const {
  if (whole_) return std::nullopt;
  std::string holder;
  if (std::optional<FileLock> lock = try_lock_shard(index, &holder)) return lock;
  notice(what_, fmt::format("shard {} is being worked on by {}; waiting for it", index, holder));
  FileLock lock = FileLock::acquire(shard_lock_path(dir_, index), LockMode::kExclusive);
  lock.record_holder(what_);
  return lock;
}

std::optional<FileLock> DatasetLock::try_lock_shard(std::int64_t index, std::string* holder) const {
  create_locks_dir(dir_);
  const fs::path file = shard_lock_path(dir_, index);
  std::optional<FileLock> lock = FileLock::try_acquire(file, LockMode::kExclusive);
  if (!lock) {
    if (holder) *holder = lock_holder(file);
    return std::nullopt;
  }
  lock->record_holder(what_);
  return lock;
}

}  // namespace graspflow::sim
