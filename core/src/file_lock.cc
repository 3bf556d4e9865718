#include "graspflow/core/file_lock.h"

#include <fcntl.h>
#include <fmt/chrono.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>

#include "graspflow/core/error.h"

namespace graspflow {
namespace {

int open_lock_file(const std::filesystem::path& file, LockMode mode) {
  int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0 && mode == LockMode::kShared && (errno == EACCES || errno == EROFS)) {
    fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 && errno == ENOENT) return -2;  // read-only folder, no lock file: nobody writes
  }
  if (fd < 0) fail(file.string(), "cannot open the lock file: {}", std::strerror(errno));
  return fd;
}

}  // namespace

FileLock::FileLock(std::filesystem::path path, int fd, LockMode mode)
    : path_(std::move(path)), fd_(fd), mode_(mode) {}

std::optional<FileLock> FileLock::try_acquire(const std::filesystem::path& file, LockMode mode) {
  const int fd = open_lock_file(file, mode);
  if (fd == -2) return FileLock(file, -1, mode);
  const int operation = (mode == LockMode::kExclusive ? LOCK_EX : LOCK_SH) | LOCK_NB;
  int status;
  do status = ::flock(fd, operation);
  while (status != 0 && errno == EINTR);
  if (status == 0) return FileLock(file, fd, mode);
  const int error = errno;
  ::close(fd);
  if (error == EWOULDBLOCK) return std::nullopt;
  fail(file.string(),
       "cannot lock: {} (does this file system support flock? see docs/reliability.md)",
       std::strerror(error));
}

FileLock FileLock::acquire(const std::filesystem::path& file, LockMode mode) {
  const int fd = open_lock_file(file, mode);
  if (fd == -2) return FileLock(file, -1, mode);
  int status;
  do status = ::flock(fd, mode == LockMode::kExclusive ? LOCK_EX : LOCK_SH);
  while (status != 0 && errno == EINTR);
  if (status != 0) {
    const int error = errno;
    ::close(fd);
    fail(file.string(),
         "cannot lock: {} (does this file system support flock? see docs/reliability.md)",
         std::strerror(error));
  }
  return FileLock(file, fd, mode);
}

FileLock::FileLock(FileLock&& other) noexcept
    : path_(std::move(other.path_)), fd_(other.fd_), mode_(other.mode_) {
  other.fd_ = -1;
}

FileLock& FileLock::operator=(FileLock&& other) noexcept {
  if (this != &other) {
    release();
    path_ = std::move(other.path_);
    fd_ = other.fd_;
    mode_ = other.mode_;
    other.fd_ = -1;
  }
  return *this;
}

FileLock::~FileLock() { release(); }

void FileLock::release() {
  if (fd_ < 0) return;
  if (mode_ == LockMode::kExclusive) (void)::ftruncate(fd_, 0);
  ::close(fd_);  // the last descriptor of the open file: the kernel drops the lock
  fd_ = -1;
}

void FileLock::record_holder(std::string_view what) {
  if (fd_ < 0 || mode_ != LockMode::kExclusive) return;
  const std::string text = lock_holder_text(what);
  if (::ftruncate(fd_, 0) != 0 ||
      ::pwrite(fd_, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size()))
    fail(path_.string(), "cannot write the lock holder: {}", std::strerror(errno));
  ::fsync(fd_);  // other NFS clients read it after taking the lock
}

std::string lock_holder_text(std::string_view what) {
  char host[256] = {};
  if (::gethostname(host, sizeof(host) - 1) != 0) std::strcpy(host, "unknown");
  const auto now = std::chrono::floor<std::chrono::seconds>(std::chrono::system_clock::now());
  return fmt::format("what={}\nhost={}\npid={}\nstarted={:%Y-%m-%dT%H:%M:%SZ}\n", what, host,
                     ::getpid(), now);
}

std::string lock_holder(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line, what, host, pid, started;
  while (std::getline(in, line)) {
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    if (key == "what") what = value;
    if (key == "host") host = value;
    if (key == "pid") pid = value;
    if (key == "started") started = value;
  }
  if (pid.empty()) return "another run (it has not recorded who it is)";
  return fmt::format("{} (pid {} on host {}, started {})", what, pid, host, started);
}

}  // namespace graspflow
