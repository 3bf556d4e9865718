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

// Fails unless `dir` exists (creating it if `create`) and a file can be created in it.
void require_writable_dir(const std::filesystem::path& dir, bool create);

}  // namespace graspflow
