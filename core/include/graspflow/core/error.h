// Errors: one exception type carrying context, thrown where the problem is found and caught at
// command or shard boundaries (tools/graspflow), which print it and exit non-zero.
#pragma once

#include <fmt/format.h>

#include <stdexcept>
#include <string>
#include <utility>

namespace graspflow {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
  // "<where>: <detail>", with both kept: a command names its own flags for the library's
  // fields (where() "task_count" is the user's --shard-count).
  Error(std::string where, std::string detail)
      : std::runtime_error(where + ": " + detail),
        where_(std::move(where)),
        detail_(std::move(detail)) {}
  const std::string& where() const { return where_; }  // "" for an Error of a whole message
  const std::string& detail() const { return detail_; }

 private:
  std::string where_, detail_;
};

// Throws Error("<where>: <formatted message>"). `where` names the function, file or field: a
// field in the library's terms (an options or config member), never a command-line flag.
template <class... Args>
[[noreturn]] void fail(std::string_view where, fmt::format_string<Args...> format, Args&&... args) {
  throw Error(std::string(where), fmt::format(format, std::forward<Args>(args)...));
}

}  // namespace graspflow
