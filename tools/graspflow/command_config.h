// A command's config as the user gave it: a --config FILE, then the command's flags that override
// its fields. The library's checks name a field in the config's terms ("unseen_per_category: 21
// exceeds instances_per_category (20)"); the user needs to know where they wrote it, so errors
// are rethrown naming the flag that set the field, else the file:
//   my.yaml: unseen_per_category: 21 exceeds instances_per_category (20)
//   --grasps-per-object: must be in [1, 1e+06], got 2000000
// (Loading errors name the file and line already: "my.yaml:3: shake.friction: must be > 0".)
#pragma once

#include <yaml-cpp/yaml.h>

#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <utility>

#include "graspflow/core/config.h"
#include "graspflow/core/error.h"

namespace graspflow::cli {

template <class C>
class CommandConfig {
 public:
  // Loads `file` (the --config value) over C's defaults; no file: `defaults`.
  explicit CommandConfig(std::string file, C defaults = C{})
      : file_(std::move(file)),
        value_(file_.empty() ? std::move(defaults) : load_config<C>(file_)) {}

  C& operator*() { return value_; }
  C* operator->() { return &value_; }
  const C& value() const { return value_; }

  // Records that `flag` set `field` (the config's path for it: "shards.shard_size").
  void set_by(std::string field, std::string flag) { flags_[std::move(field)] = std::move(flag); }

  // Runs the config's check (by default its bounds, validate_config) and returns the config. Every
  // Error is about the config: one naming a field a flag set names the flag, any other the file.
  const C& check(const std::function<void(const C&)>& check = validate_config<C>) const {
    try {
      check(value_);
    } catch (const Error& e) {
      rethrow(e, true);
    }
    return value_;
  }

  // Runs `body`, work that reads the config: an Error naming one of the config's fields (found by
  // a check that needs the work's data, "stability.neighbours: 200 exceeds the cloud's 128
  // points") is rethrown as check() does; other errors pass unchanged.
  void naming_fields(const std::function<void()>& body) const {
    try {
      body();
    } catch (const Error& e) {
      rethrow(e, false);
    }
  }

 private:
  // `any`: every Error is about the config, else only one whose where() is a field of it.
  [[noreturn]] void rethrow(const Error& e, bool any) const {
    const auto flag = flags_.find(e.where());
    if (flag != flags_.end()) throw Error(flag->second, e.detail());
    if (!file_.empty() && (any || is_field(e.where()))) throw Error(file_, e.what());
    throw;
  }

  // Whether `path` ("stability.neighbours") is a field of C: a key of its YAML dump.
  bool is_field(const std::string& path) const {
    return !path.empty() && has_key(YAML::Load(config_to_yaml(value_)), path);
  }
  static bool has_key(const YAML::Node& node, std::string_view path) {
    const std::size_t dot = path.find('.');
    if (!node.IsMap()) return false;
    const YAML::Node child = node[std::string(path.substr(0, dot))];  // const: looks, adds nothing
    if (!child) return false;
    return dot == std::string_view::npos || has_key(child, path.substr(dot + 1));
  }

  std::string file_;
  C value_;
  std::map<std::string, std::string> flags_;  // field -> flag
};

}  // namespace graspflow::cli
