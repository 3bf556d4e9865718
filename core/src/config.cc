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

namespace {

// A scalar or flow list as its YAML text (the dumps write lists in flow style).
std::string node_text(const YAML::Node& node) {
  if (node.IsScalar()) return node.Scalar();
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

// The keys of `full` whose values differ from `defaults`'s, nested as in `full`.
YAML::Node changes(const YAML::Node& full, const YAML::Node& defaults) {
  YAML::Node changed(YAML::NodeType::Map);
  for (const auto& item : full) {
    const std::string key = item.first.Scalar();
    const YAML::Node base = defaults.IsMap() ? defaults[key] : YAML::Node();
    if (item.second.IsMap()) {
      const YAML::Node inner = changes(item.second, base ? base : YAML::Node());
      if (inner.size() > 0) changed[key] = inner;
    } else if (!base || base.IsMap() || node_text(base) != node_text(item.second)) {
      changed[key] = item.second;
    }
  }
  return changed;
}

std::string first_difference(const YAML::Node& a, const YAML::Node& b, const std::string& prefix) {
  auto text = [](const YAML::Node& n) { return n ? node_text(n) : std::string("<absent>"); };
  if (a && b && a.IsMap() && b.IsMap()) {
    for (const auto& item : a) {
      const std::string key = item.first.Scalar();
      if (std::string d = first_difference(item.second, b[key], prefix + key + "."); !d.empty())
        return d;
    }
    for (const auto& item : b)
      if (!a[item.first.Scalar()])
        return first_difference(YAML::Node(), item.second, prefix + item.first.Scalar() + ".");
    return "";
  }
  if (a && b && !a.IsMap() && !b.IsMap() && node_text(a) == node_text(b)) return "";
  const std::string field = prefix.empty() ? prefix : prefix.substr(0, prefix.size() - 1);
  return fmt::format("{}: {} vs {}", field, a && a.IsMap() ? "{...}" : text(a),
                     b && b.IsMap() ? "{...}" : text(b));
}

}  // namespace

std::string yaml_changes(const std::string& full, const std::string& defaults) {
  const YAML::Node changed = changes(YAML::Load(full), YAML::Load(defaults));
  if (changed.size() == 0) return "";
  YAML::Emitter out;
  out.SetSeqFormat(YAML::Flow);
  out << changed;
  return std::string(out.c_str()) + "\n";
}

std::string yaml_first_difference(const std::string& a, const std::string& b) {
  return first_difference(YAML::Load(a), YAML::Load(b), "");
}

}  // namespace graspflow
