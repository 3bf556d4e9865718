#include "graspflow/core/atomic_file.h"

#include <fcntl.h>
#include <stdio.h>  // renameat2
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "graspflow/core/error.h"

namespace graspflow {
namespace {

std::atomic<unsigned> temp_counter{0};

void fsync_path(const std::filesystem::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) return;  // best effort: the rename below is what makes the output visible
  ::fsync(fd);
  ::close(fd);
}

// This machine's name, as a file name part (cluster tasks on several machines share folders).
const std::string& host_name() {
  static const std::string name = [] {
    char host[256] = {};
    if (::gethostname(host, sizeof(host) - 1) != 0 || host[0] == 0) return std::string("host");
    std::string text = host;
    for (char& c : text)
      if (c == '/') c = '_';
    return text;
  }();
  return name;
}

void write_content(const AtomicOutput& out, std::string_view content) {
  std::ofstream file(out.temp_path(), std::ios::binary);
  file.write(content.data(), static_cast<std::streamsize>(content.size()));
  file.flush();
  if (!file) fail(out.final_path().string(), "write failed (disk full?)");
}

}  // namespace

void require_writable_dir(const std::filesystem::path& dir, bool create) {
  std::error_code ec;
  if (create) std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir))
    fail(dir.string(), "output folder does not exist{}", ec ? " (" + ec.message() + ")" : "");
  if (::access(dir.c_str(), W_OK) != 0)
    fail(dir.string(), "output folder is not writable: {}", std::strerror(errno));
}

AtomicOutput::AtomicOutput(std::filesystem::path final_path) : final_path_(std::move(final_path)) {
  std::filesystem::path dir = final_path_.parent_path();
  if (dir.empty()) dir = ".";
  require_writable_dir(dir, false);
  temp_path_ = dir / fmt::format("{}.tmp.{}.{}.{}", final_path_.filename().string(), host_name(),
                                 ::getpid(), temp_counter.fetch_add(1));
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ignored;
    std::filesystem::remove(temp_path_, ignored);
  }
}

void AtomicOutput::commit() {
  if (!std::filesystem::exists(temp_path_))
    fail(final_path_.string(), "nothing was written to the temporary file {}", temp_path_.string());
  fsync_path(temp_path_, O_RDONLY);
  if (std::rename(temp_path_.c_str(), final_path_.c_str()) != 0)
    fail(final_path_.string(), "cannot rename {} into place: {}", temp_path_.string(),
         std::strerror(errno));
  committed_ = true;
  fsync_path(final_path_.parent_path().empty() ? "." : final_path_.parent_path(),
             O_RDONLY | O_DIRECTORY);
}

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  AtomicOutput out(path);
  write_content(out, content);
  out.commit();
}

bool write_file_if_absent(const std::filesystem::path& path, std::string_view content) {
  AtomicOutput out(path);  // never committed: its destructor removes the temporary name
  write_content(out, content);
  fsync_path(out.temp_path(), O_RDONLY);
  if (::link(out.temp_path().c_str(), path.c_str()) != 0) {
    if (errno == EEXIST) return false;
    fail(path.string(), "cannot create it from {}: {}", out.temp_path().string(),
         std::strerror(errno));
  }
  fsync_path(path.parent_path().empty() ? "." : path.parent_path(), O_RDONLY | O_DIRECTORY);
  return true;
}

namespace {

// The path without a trailing separator or "." (so that its parent is the folder holding it).
std::filesystem::path folder_name(const std::filesystem::path& path) {
  std::filesystem::path p = std::filesystem::absolute(path).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}

void fsync_parent(const std::filesystem::path& path) {
  fsync_path(path.parent_path(), O_RDONLY | O_DIRECTORY);
}

}  // namespace

AtomicFolder::AtomicFolder(std::filesystem::path final_path)
    : final_path_(folder_name(final_path)) {
  const std::filesystem::path parent = final_path_.parent_path();
  require_writable_dir(parent, true);
  temp_path_ = parent / fmt::format("{}.tmp.{}.{}", final_path_.filename().string(), ::getpid(),
                                    temp_counter.fetch_add(1));
  if (::mkdir(temp_path_.c_str(), 0777) != 0)
    fail(temp_path_.string(), "cannot create the temporary folder: {}", std::strerror(errno));
}

AtomicFolder::~AtomicFolder() {
  if (!committed_) {
    std::error_code ignored;
    std::filesystem::remove_all(temp_path_, ignored);
  }
}

void AtomicFolder::commit() {
  // rename(2) replaces an empty folder and refuses a non-empty one (ENOTEMPTY, EEXIST).
  if (std::rename(temp_path_.c_str(), final_path_.c_str()) != 0)
    fail(final_path_.string(), "cannot move {} into place: {}", temp_path_.string(),
         std::strerror(errno));
  committed_ = true;
  fsync_parent(final_path_);
}

void AtomicFolder::commit_replacing() {
  std::error_code ec;
  if (!std::filesystem::exists(final_path_, ec)) return commit();
  if (::renameat2(AT_FDCWD, temp_path_.c_str(), AT_FDCWD, final_path_.c_str(), RENAME_EXCHANGE) ==
      0) {
    // The temporary name now holds the old folder: the destructor removes it.
    fsync_parent(final_path_);
    return;
  }
  if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP)
    fail(final_path_.string(), "cannot swap {} into place: {}", temp_path_.string(),
         std::strerror(errno));
  // No atomic exchange here: the old folder aside, the new one in, the old one removed.
  const std::filesystem::path aside =
      final_path_.parent_path() / fmt::format("{}.old.{}.{}", final_path_.filename().string(),
                                              ::getpid(), temp_counter.fetch_add(1));
  if (std::rename(final_path_.c_str(), aside.c_str()) != 0)
    fail(final_path_.string(), "cannot move the old folder aside to {}: {}", aside.string(),
         std::strerror(errno));
  if (std::rename(temp_path_.c_str(), final_path_.c_str()) != 0) {
    const int error = errno;
    std::rename(aside.c_str(), final_path_.c_str());
    fail(final_path_.string(), "cannot move {} into place: {}", temp_path_.string(),
         std::strerror(error));
  }
  fsync_parent(final_path_);
  std::filesystem::remove_all(aside, ec);
  committed_ = true;
}

}  // namespace graspflow
