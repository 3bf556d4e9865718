// Advisory locks on lock files (flock(2)): a lock is held while its FileLock lives and is
// released by the kernel when the process ends, however it ends (a kill -9 included), so a lock
// is never stale. Locks are advisory: they keep out other graspflow runs, nothing else.
//
// On NFS (Linux clients, NFSv4, or NFSv3 with lockd) flock is emulated with whole-file
// byte-range locks that the server arbitrates, so it holds across machines; it does not where
// locks are node-local (mounted with "nolock" or "local_lock=flock|all", or file systems such as
// Lustre mounted "localflock" or BeeGFS without global file locks): see docs/reliability.md.
// Take each lock file at most once per process: under that emulation locks belong to the
// process, and closing any descriptor of the file drops them.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace graspflow {

enum class LockMode { kShared, kExclusive };

class FileLock {
 public:
  // Takes the lock without waiting (creating the file); std::nullopt if another holder
  // conflicts. Throws Error naming the file if it cannot lock at all (e.g. a file system
  // without flock). A shared lock in a folder that is not writable, where the lock file does
  // not exist, is granted without a file: nobody can hold it exclusively there.
  static std::optional<FileLock> try_acquire(const std::filesystem::path& file, LockMode mode);
  // Waits for the lock.
  static FileLock acquire(const std::filesystem::path& file, LockMode mode);

  FileLock(FileLock&& other) noexcept;
  FileLock& operator=(FileLock&& other) noexcept;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  ~FileLock();  // an exclusive holder empties the file, then the lock is released

  // Exclusive locks: replaces the file's text with lock_holder_text(what) (synced), so a run
  // refused by this lock can say who holds it.
  void record_holder(std::string_view what);
  const std::filesystem::path& path() const { return path_; }

 private:
  FileLock(std::filesystem::path path, int fd, LockMode mode);
  void release();
  std::filesystem::path path_;
  int fd_ = -1;
  LockMode mode_ = LockMode::kShared;
};

// "what=...\nhost=...\npid=...\nstarted=<UTC ISO 8601>\n": what a lock holder records.
std::string lock_holder_text(std::string_view what);
// "graspflow label (pid 123 on host node7, started 2026-12-15T10:31:02Z)" from the text in a
// lock file; "another run (it has not recorded who it is)" when there is none.
std::string lock_holder(const std::filesystem::path& file);

}  // namespace graspflow
