// Locks of a dataset folder (core/file_lock.h: flock, released by the kernel however a run
// ends), so runs into one folder never mix or lose work:
//
//   DIR/dataset.lock                    exclusive: a run that owns the whole folder (graspflow
//                                       label without --shard-count); shared: cluster tasks
//                                       (label --shard-count N), merge, verify
//   DIR/locks/task-IIIII-of-NNNNN.lock  exclusive: cluster task I of N, for its whole run
//   DIR/locks/shard-NNNNN.lock          exclusive: while a cluster task labels shard NNNNN, or
//                                       verify --repair removes its files
//
// A conflicting run is refused at once with an Error naming the folder and the holder (host,
// pid and start time, which exclusive holders record in their lock file). Only the shard locks
// are waited for: a task finding a shard in the hands of another task (of an overlapping
// array) waits, then sees it complete.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "graspflow/core/file_lock.h"

namespace graspflow::sim {

class DatasetLock {
 public:
  // `what` names the run in the lock file and in messages ("graspflow label").
  static DatasetLock whole_folder(const std::filesystem::path& dir, const std::string& what);
  static DatasetLock shared(const std::filesystem::path& dir, const std::string& what);
  // std::nullopt (and who holds the folder in `holder`) instead of an Error.
  static std::optional<DatasetLock> try_shared(const std::filesystem::path& dir,
                                               const std::string& what, std::string* holder);
  // Cluster task `index` of `count`: the folder shared and the task exclusively.
  static DatasetLock task(const std::filesystem::path& dir, int index, int count,
                          const std::string& what);

  bool owns_whole_folder() const { return whole_; }
  // Shard `index` exclusively, waiting for another task holding it (noting that on stderr);
  // nothing to take for a run owning the whole folder.
  std::optional<FileLock> lock_shard(std::int64_t index) const;
  // Without waiting: std::nullopt (and the holder in `holder`) if another run holds it.
  std::optional<FileLock> try_lock_shard(std::int64_t index, std::string* holder) const;

 private:
  DatasetLock(std::filesystem::path dir, std::string what, FileLock folder, bool whole);
  std::filesystem::path dir_;
  std::string what_;
  FileLock folder_;
  std::optional<FileLock> task_;
  bool whole_ = false;
};

// Who holds DIR's locks now, for messages ("" if nobody).
std::string dataset_folder_users(const std::filesystem::path& dir);

}  // namespace graspflow::sim
