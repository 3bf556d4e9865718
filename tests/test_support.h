// Helpers shared by the tests: text and error-message checks, temporary folders, whole-file
// reads, running the graspflow tool.
#pragma once

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "graspflow/core/error.h"
#include "graspflow/core/progress.h"

namespace graspflow::testing {

// The predicate-formatters behind EXPECT_CONTAINS and EXPECT_NOT_CONTAINS: on failure they
// print both expressions and both values.
inline ::testing::AssertionResult contains_format(const char* text_expr, const char* part_expr,
                                                  std::string_view text, std::string_view part) {
  if (text.find(part) != std::string_view::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << text_expr << " does not contain " << part_expr << "\n  text: \"" << text
         << "\"\n  part: \"" << part << "\"";
}
inline ::testing::AssertionResult contains_format(const char* text_expr, const char* part_expr,
                                                  std::string_view text, char part) {
  return contains_format(text_expr, part_expr, text, std::string_view(&part, 1));
}
inline ::testing::AssertionResult not_contains_format(const char* text_expr, const char* part_expr,
                                                      std::string_view text,
                                                      std::string_view part) {
  const std::size_t at = text.find(part);
  if (at == std::string_view::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << text_expr << " contains " << part_expr << " at offset " << at << "\n  text: \"" << text
         << "\"\n  part: \"" << part << "\"";
}

// While alive, the library's notices (core/progress.h) are recorded here as "source: message"
// lines instead of being dropped; progress is not shown.
class CapturedNotices final : public Reporter {
 public:
  CapturedNotices() : previous_(set_reporter(this)) {}
  ~CapturedNotices() override { set_reporter(previous_); }
  CapturedNotices(const CapturedNotices&) = delete;
  CapturedNotices& operator=(const CapturedNotices&) = delete;
  void notice(std::string_view source, std::string_view message) override {
    lines_.push_back(fmt::format("{}: {}", source, message));
  }
  bool shows_progress() const override { return false; }
  void progress(const ProgressState&) override {}
  const std::vector<std::string>& lines() const { return lines_; }

 private:
  Reporter* previous_;
  std::vector<std::string> lines_;
};

}  // namespace graspflow::testing

// EXPECT_CONTAINS(text, part): `text` (anything a std::string_view is made from) contains
// `part` (a string or a char). Takes `<< extra` context like any EXPECT_.
#define EXPECT_CONTAINS(text, part) \
  EXPECT_PRED_FORMAT2(::graspflow::testing::contains_format, text, part)
#define ASSERT_CONTAINS(text, part) \
  ASSERT_PRED_FORMAT2(::graspflow::testing::contains_format, text, part)
// EXPECT_NOT_CONTAINS(text, part): `part` occurs nowhere in `text`.
#define EXPECT_NOT_CONTAINS(text, part) \
  EXPECT_PRED_FORMAT2(::graspflow::testing::not_contains_format, text, part)
#define ASSERT_NOT_CONTAINS(text, part) \
  ASSERT_PRED_FORMAT2(::graspflow::testing::not_contains_format, text, part)

// EXPECT_THROW_MESSAGE(statement, part, ...): `statement` throws a graspflow::Error whose
// message contains every `part` (strings). Another exception type is not caught: the test fails
// with it. ASSERT_THROW_MESSAGE also ends the test when nothing is thrown or a part is missing.
#define GRASPFLOW_THROW_MESSAGE_(statement, check, fail, ...)                          \
  do {                                                                                 \
    bool thrown_ = false;                                                              \
    try {                                                                              \
      statement;                                                                       \
    } catch (const ::graspflow::Error& e_) {                                           \
      thrown_ = true;                                                                  \
      for (const std::string& part_ : std::initializer_list<std::string>{__VA_ARGS__}) \
        check(e_.what(), part_) << "from: " #statement;                                \
    }                                                                                  \
    if (!thrown_) fail() << "expected a graspflow::Error from: " #statement;           \
  } while (false)
#define EXPECT_THROW_MESSAGE(statement, ...) \
  GRASPFLOW_THROW_MESSAGE_(statement, EXPECT_CONTAINS, ADD_FAILURE, __VA_ARGS__)
#define ASSERT_THROW_MESSAGE(statement, ...) \
  GRASPFLOW_THROW_MESSAGE_(statement, ASSERT_CONTAINS, FAIL, __VA_ARGS__)

namespace graspflow::testing {

namespace fs = std::filesystem;

// A fresh temporary folder, removed with everything in it when the TempDir goes.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "graspflow_test_XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr)
      throw std::runtime_error(fmt::format("mkdtemp {}: {}", pattern, std::strerror(errno)));
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

// The message of the graspflow::Error `f` throws; "" if it throws none. For a message checked
// several ways (EXPECT_NOT_CONTAINS, or one message kept for later); otherwise
// EXPECT_THROW_MESSAGE says it in one line.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const ::graspflow::Error& e) {
    return e.what();
  }
  return "";
}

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

// Starts `graspflow ARGS` in the background (its output discarded); returns its pid, a child of
// this process, for kill_when_exists().
inline pid_t start_graspflow(const std::string& args) {
  const std::string cmd = fmt::format("exec {} {} >/dev/null 2>&1", GRASPFLOW_BIN, args);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}
#endif

// Kills child `pid` with SIGKILL as soon as `path` exists, and reaps it. False (the child reaped
// too) if the child ended first or `path` did not appear within `timeout_s`.
inline bool kill_when_exists(pid_t pid, const fs::path& path, double timeout_s = 120) {
  for (int waited_ms = 0; waited_ms < timeout_s * 1000; waited_ms += 5) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;  // it ended on its own
    if (fs::exists(path)) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
    }
    ::usleep(5000);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return false;
}

}  // namespace graspflow::testing
