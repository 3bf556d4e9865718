// Outputs appear atomically: they are written under a temporary name in the destination folder
// and renamed into place only once complete, so a crash or a full disk never leaves a file that
// looks finished. Temporary names match "*.tmp.*" (ignored by resume and by git):
// NAME.tmp.HOST.PID.N, unique across the machines sharing a folder.
#pragma once

#include <filesystem>
#include <string_view>

namespace graspflow {

class AtomicOutput {
 public:
  // Fails (with the path in the message) if the destination folder does not exist or is not
  // writable. Does not create the temporary file: the caller writes temp_path().
  explicit AtomicOutput(std::filesystem::path final_path);
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  ~AtomicOutput();  // removes the temporary file unless committed

  const std::filesystem::path& temp_path() const { return temp_path_; }
  const std::filesystem::path& final_path() const { return final_path_; }
  // Flushes the temporary file to disk and renames it onto the final path.
  void commit();

 private:
  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

// Writes `content` to `path` atomically.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);
// Writes `content` to `path` atomically unless `path` exists (then returns false and leaves it
// alone): of several processes racing to create it, on one machine or over NFS (link(2) is
// atomic there too), exactly one wins.
bool write_file_if_absent(const std::filesystem::path& path, std::string_view content);

// A folder that appears whole: written under a temporary sibling name ("NAME.tmp.PID.N") and
// moved onto its final name by commit(). Until then the final name is untouched; a failure
// removes the temporary folder, a kill leaves it beside the final name. The final name may be
// missing or an empty folder; commit_replacing() swaps a non-empty one out in one step where the
// filesystem can (Linux renameat2 RENAME_EXCHANGE: ext4, xfs, btrfs, tmpfs; not NFS), else renames
// it aside ("NAME.old.PID.N") and the new folder in, and then removes the old one.
class AtomicFolder {
 public:
  // Creates the temporary folder (and the final folder's parents); errors name the path.
  explicit AtomicFolder(std::filesystem::path final_path);
  AtomicFolder(const AtomicFolder&) = delete;
  AtomicFolder& operator=(const AtomicFolder&) = delete;
  ~AtomicFolder();  // removes the temporary folder unless committed

  const std::filesystem::path& temp_path() const { return temp_path_; }
  const std::filesystem::path& final_path() const { return final_path_; }
  // Moves the folder onto the final name, which must be missing or an empty folder.
  void commit();
  // Moves the folder onto the final name, replacing what is there.
  void commit_replacing();

 private:
  std::filesystem::path final_path_;
  std::filesystem::path temp_path_;
  bool committed_ = false;
};

// Fails unless `dir` exists (creating it if `create`) and a file can be created in it.
void require_writable_dir(const std::filesystem::path& dir, bool create);

}  // namespace graspflow
