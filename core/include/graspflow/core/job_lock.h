// Locks of a job's output folder (file_lock.h: flock, released by the kernel however a run
// ends), so runs into one folder never mix or lose work. For a dataset folder (resumable_job.h
// names the others' folder lock):
//
//   DIR/dataset.lock                    exclusive: a run that owns the whole folder (graspflow
//                                       label without --shard-count); shared: cluster tasks
//                                       (label --shard-count N), merge, verify
//   DIR/locks/task-IIIII-of-NNNNN.lock  exclusive: cluster task I of N, for its whole run
//   DIR/locks/ITEM.lock                 exclusive: while a cluster task works on one item
//                                       (shard-NNNNN, file-NAME.h5), or verify --repair removes
//                                       a shard's files
//
// A conflicting run is refused at once with an Error naming the folder and the holder (host,
// pid and start time, which exclusive holders record in their lock file). Only the item locks
// are waited for: a task finding an item in the hands of another task (of an overlapping
// array) waits, then sees it complete.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "graspflow/core/file_lock.h"

namespace graspflow {

// The folder lock of dataset folders and relabel outputs, relative to the folder.
inline constexpr const char* kDatasetLockFile = "dataset.lock";

class JobLock {
 public:
  // `what` names the run in the lock file and in messages ("graspflow label"); `lock_file` is
  // the folder's lock, relative to `dir` (its parent folders are created).
  static JobLock whole_folder(const std::filesystem::path& dir, const std::string& what,
                              const std::filesystem::path& lock_file = kDatasetLockFile);
  static JobLock shared(const std::filesystem::path& dir, const std::string& what);
  // std::nullopt (and who holds the folder in `holder`) instead of an Error.
  static std::optional<JobLock> try_shared(const std::filesystem::path& dir,
                                           const std::string& what, std::string* holder);
  // Cluster task `index` of `count`: the folder shared and the task exclusively.
  static JobLock task(const std::filesystem::path& dir, int index, int count,
                      const std::string& what);

  bool owns_whole_folder() const { return whole_; }
  // Item `name` (DIR/locks/NAME.lock) exclusively, waiting for another task holding it (a
  // notice says so); nothing to take for a run owning the whole folder.
  std::optional<FileLock> lock_item(const std::string& name) const;
  // Without waiting: std::nullopt (and the holder in `holder`) if another run holds it.
  std::optional<FileLock> try_lock_item(const std::string& name, std::string* holder) const;

 private:
  JobLock(std::filesystem::path dir, std::string what, FileLock folder, bool whole);
  std::filesystem::path dir_;
  std::string what_;
  FileLock folder_;
  std::optional<FileLock> task_;
  bool whole_ = false;
};

// Who holds DIR's locks now, for messages ("" if nobody).
std::string folder_users(const std::filesystem::path& dir,
                         const std::filesystem::path& lock_file = kDatasetLockFile);

}  // namespace graspflow
