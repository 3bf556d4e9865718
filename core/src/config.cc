#include "graspflow/core/config.h"

#include <fmt/ranges.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace graspflow {

bool Bounds::contains(double v) const {
  const bool above = min_exclusive ? v > min : v >= min;
  const bool below = max_exclusive ? v < max : v <= max;
  return above && below;
}

std::string Bounds::describe() const {
  const bool has_min = std::isfinite(min), has_max = std::isfinite(max);
  if (has_min && has_max)
    return fmt::format("in {}{}, {}{}", min_exclusive ? "(" : "[", min, max,
                       max_exclusive ? ")" : "]");
  if (has_min) return fmt::format("{} {}", min_exclusive ? ">" : ">=", min);
  if (has_max) return fmt::format("{} {}", max_exclusive ? "<" : "<=", max);
  return "any number";
}

namespace config_detail {

std::string type_name(const std::type_info& type) {
  if (type == typeid(bool)) return "true or false";
  if (type == typeid(double) || type == typeid(float)) return "a number";
  if (type == typeid(std::string)) return "a string";
  return "an integer";
}

std::optional<std::string> check_bounds(double value, const Bounds& bounds) {
  if (bounds.contains(value)) return std::nullopt;
  return fmt::format("must be {}, got {}", bounds.describe(), value);
}

}  // namespace config_detail

ConfigReader::ConfigReader(YAML::Node node, std::string file, std::string prefix)
    : node_(std::move(node)), file_(std::move(file)), prefix_(std::move(prefix)) {
  // yaml-cpp keeps every entry of a mapping but a lookup finds the first: a repeated key would
  // silently lose its later value.
  if (!node_.IsMap()) return;
  std::map<std::string, int, std::less<>> first_line;
  for (const auto& item : node_) {
    const std::string key = item.first.as<std::string>();
    const int line = item.first.Mark().line + 1;
    if (const auto [it, inserted] = first_line.emplace(key, line); !inserted)
      fail(fmt::format("{}:{}", file_, line), "duplicate key '{}{}' (first at line {})", prefix_,
           key, it->second);
  }
}

YAML::Node ConfigReader::lookup(std::string_view key) {
  claimed_.emplace(key);
  // const access never inserts into the node.
  const YAML::Node& node = node_;
  return node[std::string(key)];
}

void ConfigReader::fail_at(const YAML::Node& node, std::string_view key,
                           const std::string& problem) const {
  fail(fmt::format("{}:{}", file_, node.Mark().line + 1), "{}: {}", path(key), problem);
}

void ConfigReader::choice(std::string_view key, std::string& value,
                          std::initializer_list<std::string_view> allowed) {
  YAML::Node child = lookup(key);
  if (!child) return;
  std::string parsed;
  parse(child, key, parsed);
  for (std::string_view a : allowed)
    if (a == parsed) {
      value = parsed;
      return;
    }
  fail_at(child, key, fmt::format("'{}' is not one of: {}", parsed, fmt::join(allowed, ", ")));
}

void ConfigReader::finish() const {
  std::vector<std::string> known(claimed_.begin(), claimed_.end());
  for (const auto& item : node_) {
    const std::string key = item.first.as<std::string>();
    if (!claimed_.contains(key))
      fail(fmt::format("{}:{}", file_, item.first.Mark().line + 1),
           "unknown key '{}{}' (known: {})", prefix_, key, fmt::join(known, ", "));
  }
}

void ConfigValidator::choice(std::string_view key, const std::string& value,
                             std::initializer_list<std::string_view> allowed) {
  for (std::string_view a : allowed)
    if (a == value) return;
  fail(prefix_ + std::string(key), "'{}' is not one of: {}", value, fmt::join(allowed, ", "));
}

YAML::Node parse_yaml_text(const std::string& text, const std::string& file) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    fail(fmt::format("{}:{}", file, e.mark.line + 1), "YAML syntax error: {}", e.msg);
  }
}

std::string read_text_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file.string(), "cannot open file for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace graspflow
