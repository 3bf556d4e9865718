// Strict configuration. A config is a plain struct whose members carry their defaults; it lists
// its fields once, in a visit() member, and gets strict YAML loading, dumping and validation from
// that one list:
//
//   struct ShakeConfig {
//     double close_time_s = 0.4;
//     std::string order = "translate_first";
//     template <class V> void visit(V& v) {
//       v("close_time_s", close_time_s, positive());
//       v.choice("order", order, {"translate_first", "rotate_first"});
//       v.retired("shake_count");  // a field that no longer exists
//     }
//   };
//
// Loading rejects unknown keys, wrong types and out-of-range values with "file:line: key: problem".
// A retired key (a field that was removed) is accepted with any value and ignored, so that the
// configs stored in older outputs (dataset.json, shards) still load; it is never written.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "graspflow/core/error.h"

namespace graspflow {

// Allowed range of a numeric field.
struct Bounds {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;
  bool contains(double v) const;
  std::string describe() const;
};
constexpr Bounds positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
constexpr Bounds non_negative() { return {0.0, std::numeric_limits<double>::infinity()}; }
constexpr Bounds in_range(double lo, double hi) { return {lo, hi}; }
constexpr Bounds unit_interval() { return {0.0, 1.0}; }

namespace config_detail {

template <class T>
struct is_vector : std::false_type {};
template <class T>
struct is_vector<std::vector<T>> : std::true_type {};
template <class T>
struct is_array : std::false_type {};
template <class T, std::size_t N>
struct is_array<std::array<T, N>> : std::true_type {};

std::string type_name(const std::type_info& type);
// Checks every element of a numeric value against bounds; returns a problem or nothing.
std::optional<std::string> check_bounds(double value, const Bounds& bounds);

template <class T>
void for_each_number(const T& value, auto&& f) {
  if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
    f(static_cast<double>(value));
  } else if constexpr (is_vector<T>::value || is_array<T>::value) {
    for (const auto& e : value) for_each_number(e, f);
  }
}

}  // namespace config_detail

// Reads a YAML mapping into a config struct, strictly.
class ConfigReader {
 public:
  ConfigReader(YAML::Node node, std::string file, std::string prefix);

  template <class T>
  void operator()(std::string_view key, T& value, Bounds bounds = {}) {
    YAML::Node child = lookup(key);
    if (!child) return;
    T parsed{};
    parse(child, key, parsed);
    config_detail::for_each_number(parsed, [&](double v) {
      if (auto problem = config_detail::check_bounds(v, bounds)) fail_at(child, key, *problem);
    });
    value = std::move(parsed);
  }

  void choice(std::string_view key, std::string& value,
              std::initializer_list<std::string_view> allowed);
  // A removed field: claimed (not an unknown key), its value ignored.
  void retired(std::string_view key) { lookup(key); }

  template <class S>
  void section(std::string_view key, S& sub) {
    YAML::Node child = lookup(key);
    if (!child) return;
    if (!child.IsMap()) fail_at(child, key, "expected a mapping");
    ConfigReader reader(child, file_, path(key) + ".");
    sub.visit(reader);
    reader.finish();
  }

  // Fails on any key of the mapping that no field claimed.
  void finish() const;

 private:
  YAML::Node lookup(std::string_view key);
  std::string path(std::string_view key) const { return prefix_ + std::string(key); }
  [[noreturn]] void fail_at(const YAML::Node& node, std::string_view key,
                            const std::string& problem) const;

  template <class T>
  void parse(const YAML::Node& node, std::string_view key, T& out) {
    if constexpr (config_detail::is_vector<T>::value) {
      if (!node.IsSequence()) fail_at(node, key, "expected a list");
      out.clear();
      for (const auto& item : node) {
        typename T::value_type element{};
        parse(item, key, element);
        out.push_back(std::move(element));
      }
    } else if constexpr (config_detail::is_array<T>::value) {
      if (!node.IsSequence() || node.size() != out.size())
        fail_at(node, key, fmt::format("expected a list of {} values", out.size()));
      for (std::size_t i = 0; i < out.size(); ++i) parse(node[i], key, out[i]);
    } else {
      if (!node.IsScalar()) fail_at(node, key, "expected a single value");
      try {
        out = node.as<T>();
      } catch (const YAML::Exception&) {
        fail_at(node, key,
                fmt::format("expected {}, got '{}'", config_detail::type_name(typeid(T)),
                            node.Scalar()));
      }
      if constexpr (std::is_floating_point_v<T>) {
        if (!std::isfinite(out)) fail_at(node, key, "must be a finite number");
      }
    }
  }

  YAML::Node node_;
  std::string file_;
  std::string prefix_;
  std::set<std::string, std::less<>> claimed_;
};

// Writes a config struct as YAML (for configs/ files and for the copy stored in every output).
class ConfigWriter {
 public:
  explicit ConfigWriter(YAML::Emitter& out) : out_(out) {}
  template <class T>
  void operator()(std::string_view key, const T& value, Bounds = {}) {
    out_ << YAML::Key << std::string(key) << YAML::Value;
    if constexpr (config_detail::is_vector<T>::value || config_detail::is_array<T>::value) {
      out_ << YAML::Flow << YAML::BeginSeq;
      for (const auto& e : value) scalar(e);
      out_ << YAML::EndSeq;
    } else {
      scalar(value);
    }
  }
  void choice(std::string_view key, const std::string& value,
              std::initializer_list<std::string_view>) {
    (*this)(key, value);
  }
  void retired(std::string_view) {}
  template <class S>
  void section(std::string_view key, const S& sub) {
    out_ << YAML::Key << std::string(key) << YAML::Value << YAML::BeginMap;
    const_cast<S&>(sub).visit(*this);
    out_ << YAML::EndMap;
  }

 private:
  template <class T>
  void scalar(const T& value) {
    // Shortest text that reads back to the same double: 0.004, not 0.0040000000000000001.
    if constexpr (std::is_floating_point_v<T>)
      out_ << fmt::format("{}", value);
    else
      out_ << value;
  }
  YAML::Emitter& out_;
};

// Checks values set in code (command-line overrides) against the same bounds the loader uses.
class ConfigValidator {
 public:
  explicit ConfigValidator(std::string prefix) : prefix_(std::move(prefix)) {}
  template <class T>
  void operator()(std::string_view key, const T& value, Bounds bounds = {}) {
    config_detail::for_each_number(value, [&](double v) {
      if (!std::isfinite(v)) fail(prefix_ + std::string(key), "must be a finite number");
      if (auto problem = config_detail::check_bounds(v, bounds))
        fail(prefix_ + std::string(key), "{}", *problem);
    });
  }
  void choice(std::string_view key, const std::string& value,
              std::initializer_list<std::string_view> allowed);
  void retired(std::string_view) {}
  template <class S>
  void section(std::string_view key, const S& sub) {
    ConfigValidator inner(prefix_ + std::string(key) + ".");
    const_cast<S&>(sub).visit(inner);
  }

 private:
  std::string prefix_;
};

// Parses YAML text, naming `file` in every error. An empty document leaves the defaults.
template <class C>
void load_config_text(const std::string& text, const std::string& file, C& config);

YAML::Node parse_yaml_text(const std::string& text, const std::string& file);
std::string read_text_file(const std::filesystem::path& file);

// Loads a YAML file over the defaults of C.
template <class C>
C load_config(const std::filesystem::path& file) {
  C config;
  load_config_text(read_text_file(file), file.string(), config);
  return config;
}

template <class C>
void load_config_text(const std::string& text, const std::string& file, C& config) {
  YAML::Node root = parse_yaml_text(text, file);
  if (!root || root.IsNull()) return;
  if (!root.IsMap())
    fail(fmt::format("{}:{}", file, root.Mark().line + 1), "expected a mapping at the top level");
  ConfigReader reader(root, file, "");
  config.visit(reader);
  reader.finish();
}

template <class C>
void validate_config(const C& config) {
  ConfigValidator validator("");
  const_cast<C&>(config).visit(validator);
}

template <class C>
std::string config_to_yaml(const C& config) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  ConfigWriter writer(out);
  const_cast<C&>(config).visit(writer);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

// The fields of one full config dump that differ from another's (both from config_to_yaml), as
// YAML of the same nesting; "" when none differ.
std::string yaml_changes(const std::string& full, const std::string& defaults);
// The first field (in dump order) whose value differs between two full dumps, as
// "shake.friction: 1 vs 1.2"; "" when they are the same.
std::string yaml_first_difference(const std::string& a, const std::string& b);

// What `config` sets differently from C's defaults, as YAML (as Drake's SaveYamlString with
// defaults writes only those): "" for the defaults.
template <class C>
std::string config_changes_yaml(const C& config) {
  return yaml_changes(config_to_yaml(config), config_to_yaml(C{}));
}

// Whether two stored configs (YAML texts as written into outputs, possibly by older releases)
// mean the same config of type C today: each is read over today's defaults, so a field added
// since with a default that keeps the old behaviour, or one retired, makes no difference; a
// value that differs does. Returns the first differing field ("" when the same); a text that
// does not load throws, naming `file_a` or `file_b`.
template <class C>
std::string config_difference(const std::string& a, const std::string& file_a, const std::string& b,
                              const std::string& file_b) {
  if (a == b) return "";
  C config_a, config_b;
  load_config_text(a, file_a, config_a);
  load_config_text(b, file_b, config_b);
  return yaml_first_difference(config_to_yaml(config_a), config_to_yaml(config_b));
}

}  // namespace graspflow
