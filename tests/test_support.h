// Helpers shared by the tests: temporary folders, whole-file reads, running the graspflow tool.
#pragma once

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

// Expects `statement` to throw a std::exception whose what() contains `substring`.
#define EXPECT_THROW_MESSAGE(statement, substring)                                     \
  do {                                                                                 \
    try {                                                                              \
      statement;                                                                       \
      ADD_FAILURE() << "expected an exception from: " #statement;                      \
    } catch (const std::exception& e_) {                                               \
      EXPECT_NE(std::string(e_.what()).find(substring), std::string::npos)             \
          << "message '" << e_.what() << "' does not contain '" << (substring) << "'"; \
    }                                                                                  \
  } while (false)

namespace graspflow::testing {

namespace fs = std::filesystem;

// A fresh temporary folder, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "graspflow_test_XXXXXX").string();
    path_ = ::mkdtemp(pattern.data());
  }
  ~TempDir() { fs::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

inline std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

#ifdef GRASPFLOW_BIN
// Runs `graspflow ARGS`; returns its exit status, with stdout and stderr in `out`, `err`.
inline int run_graspflow(const std::string& args, std::string* err, std::string* out = nullptr) {
  TempDir log;
  const std::string cmd = fmt::format("{} {} >{} 2>{}", GRASPFLOW_BIN, args, (log / "out").string(),
                                      (log / "err").string());
  const int status = std::system(cmd.c_str());
  if (err) *err = read_bytes(log / "err");
  if (out) *out = read_bytes(log / "out");
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
#endif

}  // namespace graspflow::testing
