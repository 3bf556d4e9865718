#include "option_checks.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <system_error>

namespace graspflow::cli {
namespace {

// The validator names that mark this file's checks (check_option_values looks for them); a
// number check's name goes on with what it allows ("graspflow integer: a positive integer").
constexpr std::string_view kOtherCheck = "graspflow";
constexpr std::string_view kIntegerCheck = "graspflow integer: ";
constexpr std::string_view kNumberCheck = "graspflow number: ";

std::optional<double> number_of(const std::string& text) {
  double value = 0;
  const char* end = text.data() + text.size();
  const auto [stop, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || stop != end || text.empty()) return std::nullopt;
  return value;
}

// A check of the number an option's text holds: `allowed` says what the value must be ("a
// positive integer"). The text is a valid number by then (check_option_values' text checks run
// first), but a check says what is wrong with any text.
CLI::Validator number_check(std::string_view kind, std::string description, std::string allowed,
                            std::function<bool(double)> ok) {
  const std::string name = std::string(kind) + allowed;
  return CLI::Validator(
      [allowed, ok](std::string& text) -> std::string {
        const std::optional<double> value = number_of(text);
        if (!value) return fmt::format("'{}' is not {}", text, allowed);
        if (!ok(*value)) return fmt::format("{} is not {}", text, allowed);
        return "";
      },
      std::move(description), name);
}

// Integer options: decimal digits (a leading '-' only for signed options) within T, rewritten to
// plain decimal for CLI11's conversion. `allowed` is what the option's own check allows ("a
// positive integer"), said of text that is no integer; "" for an option without one.
template <class T>
CLI::Validator strict_integer(const std::string& allowed) {
  const std::string range = fmt::format("an integer from {} to {}", std::numeric_limits<T>::min(),
                                        std::numeric_limits<T>::max());
  return CLI::Validator(
      [range, allowed](std::string& text) -> std::string {
        T value{};
        const char* end = text.data() + text.size();
        const auto [stop, ec] = std::from_chars(text.data(), end, value);
        if (ec == std::errc::result_out_of_range) return fmt::format("{} is not {}", text, range);
        if (ec != std::errc() || stop != end || text.empty())
          return fmt::format("'{}' is not {} (decimal digits only)", text,
                             allowed.empty() ? range : allowed);
        text = std::to_string(value);
        return "";
      },
      "");
}

// Floating-point options: a finite number in decimal ("0.5", "-3", "1e-3").
std::string strict_number(std::string& text) {
  const std::optional<double> value = number_of(text);
  if (!value) return fmt::format("'{}' is not a number", text);
  if (!std::isfinite(*value)) return fmt::format("{} is not a finite number", text);
  return "";
}

bool has_type(const std::string& type_name, const std::string& type) {
  return type_name.starts_with(type) &&
         (type_name.size() == type.size() || type_name[type.size()] == ':' ||
          type_name[type.size()] == ' ');
}

// Edits between a and b (insertions, deletions, substitutions and swaps of two neighbours: the
// optimal string alignment distance).
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min(
          {d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

std::string suggestion(const std::string& word, const std::vector<std::string>& known) {
  const std::string close = closest_name(word, known);
  return close.empty() ? "" : fmt::format("; did you mean '{}'?", close);
}

// The named subcommands `app` lists in its help, in the order they were added.
std::vector<std::string> command_names(CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    if (!sub->get_name().empty() && !sub->get_group().empty()) names.push_back(sub->get_name());
  return names;
}

std::vector<std::string> option_names(CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* option : app.get_options()) {
    for (const std::string& name : option->get_lnames()) names.push_back("--" + name);
    for (const std::string& name : option->get_snames()) names.push_back("-" + name);
  }
  return names;
}

bool is_option_word(const std::string& word) {
  return word.size() > 1 && word[0] == '-' && !number_of(word);
}

// The message for `word`, which `app` (at `path`, "graspflow perf") did not take.
std::string stray_word_message(CLI::App& app, const std::string& path, const std::string& word) {
  if (is_option_word(word)) {
    const std::string name = word.substr(0, word.find('='));
    return fmt::format("{}: unknown option '{}'{}", path, name,
                       suggestion(name, option_names(app)));
  }
  const std::vector<std::string> commands = command_names(app);
  if (!commands.empty()) {
    return fmt::format("{}: '{}' is not a command (commands: {}){}", path, word,
                       fmt::join(commands, ", "), suggestion(word, commands));
  }
  std::vector<std::string> arguments;
  for (const CLI::Option* option : app.get_options())
    if (option->get_positional()) arguments.push_back(option->get_name(true));
  const std::string takes = arguments.empty() ? "only options"
                            : arguments.size() == 1
                                ? "one argument, " + arguments[0]
                                : fmt::format("the arguments {}", fmt::join(arguments, ", "));
  return fmt::format("{}: unexpected argument '{}' ({} takes {})", path, word, app.get_name(),
                     takes);
}

}  // namespace

const CLI::Validator PositiveInteger =
    number_check(kIntegerCheck, "POSITIVE", "a positive integer", [](double v) { return v > 0; });
const CLI::Validator NonNegativeInteger = number_check(
    kIntegerCheck, "NONNEGATIVE", "a non-negative integer", [](double v) { return v >= 0; });
const CLI::Validator PositiveNumber =
    number_check(kNumberCheck, "POSITIVE", "a positive number", [](double v) { return v > 0; });
const CLI::Validator NonNegativeNumber = number_check(
    kNumberCheck, "NONNEGATIVE", "a non-negative number", [](double v) { return v >= 0; });

CLI::Validator IntegerRange(std::int64_t min, std::int64_t max) {
  // Compared as doubles: exact for the small bounds options have.
  return number_check(kIntegerCheck, fmt::format("INT in [{} - {}]", min, max),
                      fmt::format("an integer from {} to {}", min, max), [min, max](double v) {
                        return v >= static_cast<double>(min) && v <= static_cast<double>(max);
                      });
}

const CLI::Validator ExistingFile(
    [](std::string& path) -> std::string {
      std::error_code ec;
      const auto status = std::filesystem::status(path, ec);
      if (!std::filesystem::exists(status)) return fmt::format("{} does not exist", path);
      if (std::filesystem::is_directory(status))
        return fmt::format("{} is a folder, not a file", path);
      return "";
    },
    "FILE", std::string(kOtherCheck));

const CLI::Validator ExistingDirectory(
    [](std::string& path) -> std::string {
      std::error_code ec;
      const auto status = std::filesystem::status(path, ec);
      if (!std::filesystem::exists(status)) return fmt::format("{} does not exist", path);
      if (!std::filesystem::is_directory(status))
        return fmt::format("{} is a file, not a folder", path);
      return "";
    },
    "DIR", std::string(kOtherCheck));

CLI::Validator OneOf(std::vector<std::string> names) {
  const std::string description = fmt::format("{{{}}}", fmt::join(names, ","));
  return CLI::Validator(
      [names](std::string& text) -> std::string {
        if (std::find(names.begin(), names.end(), text) != names.end()) return "";
        return fmt::format("'{}' is not one of {}{}", text, fmt::join(names, ", "),
                           suggestion(text, names));
      },
      description, std::string(kOtherCheck));
}

std::string closest_name(const std::string& word, const std::vector<std::string>& known) {
  // A typo of a short word is most words: allow one edit from 3 letters, two from 6.
  const std::size_t allowed = word.size() >= 6 ? 2 : word.size() >= 3 ? 1 : 0;
  std::string best;
  std::size_t best_distance = allowed + 1;
  for (const std::string& name : known) {
    const std::size_t d = edit_distance(word, name);
    if (d < best_distance) {
      best = name;
      best_distance = d;
    }
  }
  if (!best.empty() || word.size() < 3) return best;
  std::string completion;  // "obj" for "objects", when nothing else starts so
  for (const std::string& name : known)
    if (name.starts_with(word)) {
      if (!completion.empty()) return "";
      completion = name;
    }
  return completion;
}

std::string not_one_of(const std::string& word, const std::string& what,
                       const std::vector<std::string>& known) {
  return fmt::format("'{}' is not a {} ({}s: {}){}", word, what, what, fmt::join(known, ", "),
                     suggestion(word, known));
}

void check_option_values(CLI::App& app) {
  for (CLI::Option* option : app.get_options()) {
    const std::string type = option->get_type_name();
    const bool integer = has_type(type, "UINT") || has_type(type, "INT");
    const bool number = has_type(type, "FLOAT");
    std::string allowed;  // by the option's integer check
    for (int i = 0;; ++i) {
      const CLI::Validator* check = nullptr;
      try {
        check = option->get_validator(i);
      } catch (const CLI::OptionNotFound&) {
        break;
      }
      const std::string& name = check->get_name();
      const auto refuse = [&](std::string_view problem) {
        throw std::logic_error(fmt::format("{} {}: {} (tools/graspflow/option_checks.h)",
                                           app.get_name(), option->get_name(), problem));
      };
      // CLI11's checks (PositiveNumber, ExistingFile, IsMember...) have a description for the
      // help and no name; a callback (Option::each) neither.
      if (!name.starts_with(kOtherCheck) && !check->get_description().empty())
        refuse(fmt::format("CLI11's check {} (CLI11's messages)", check->get_description()));
      if (name.starts_with(kIntegerCheck)) {
        if (!integer) refuse("an integer check on a non-integer option");
        allowed = name.substr(kIntegerCheck.size());
      }
      if (name.starts_with(kNumberCheck) && !number)
        refuse("a number check on a non-number option");
    }
    // The text checks run first (transform puts them in front; check() would drop the rewrite).
    if (has_type(type, "UINT"))
      option->transform(strict_integer<std::uint64_t>(allowed));
    else if (has_type(type, "INT"))
      option->transform(strict_integer<std::int64_t>(allowed));
    else if (number)
      option->transform(CLI::Validator(strict_number, ""));
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    check_option_values(*sub);
}

namespace {

// CLI11 says "Could not convert: --width = 99999999999" of a value its conversion refused. For an
// integer option that is a value within 64 bits (strict_integer took it) beyond the option's
// type: graspflow's signed options are int or std::int64_t (and its unsigned ones 64-bit), so int.
std::optional<std::string> conversion_message(CLI::App& root, const std::string& what) {
  constexpr std::string_view kPrefix = "Could not convert: ";
  if (!what.starts_with(kPrefix)) return std::nullopt;
  const std::size_t equals = what.find(" = ", kPrefix.size());
  if (equals == std::string::npos) return std::nullopt;
  const std::string name = what.substr(kPrefix.size(), equals - kPrefix.size());
  const std::string text = what.substr(equals + 3);
  std::int64_t value = 0;
  const auto [stop, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || stop != text.data() + text.size()) return std::nullopt;
  using Int = std::numeric_limits<int>;
  if (value >= Int::min() && value <= Int::max()) return std::nullopt;
  for (CLI::App* app = &root; app != nullptr;) {
    if (const CLI::Option* option = app->get_option_no_throw(name))
      if (has_type(option->get_type_name(), "INT"))
        return fmt::format("{}: {} is not an integer from {} to {}", name, text, Int::min(),
                           Int::max());
    const std::vector<CLI::App*> parsed = app->get_subcommands();
    app = parsed.empty() ? nullptr : parsed.front();
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> usage_message(const CLI::App& root, const CLI::ParseError& error) {
  if (error.get_exit_code() == 0) return std::nullopt;  // --help, --version
  // A word not taken first, whatever CLI11 found: the other errors are often its consequence
  // (a value typed without its option).
  CLI::App* app = const_cast<CLI::App*>(&root);  // CLI11 lists subcommands only through non-const
  std::string path = "graspflow";
  for (;;) {
    const std::vector<std::string> stray = app->remaining();
    if (!stray.empty()) return stray_word_message(*app, path, stray.front());
    const std::vector<CLI::App*> parsed = app->get_subcommands();
    if (parsed.empty()) break;
    app = parsed.front();
    path += " " + app->get_name();
  }
  if (error.get_name() == "ConversionError")
    return conversion_message(const_cast<CLI::App&>(root), error.what());
  if (error.get_name() != "RequiredError") return std::nullopt;
  const std::vector<std::string> commands = command_names(*app);
  if (!commands.empty() && app->get_require_subcommand_min() > 0)
    return fmt::format("{}: give a command (commands: {})", path, fmt::join(commands, ", "));
  // CLI11 says "name is required" of a missing argument.
  for (const CLI::Option* option : app->get_options())
    if (option->get_positional() && option->get_required() && option->count() == 0)
      return fmt::format("{}: give the {} ({})", path, option->get_name(true),
                         option->get_description());
  return std::nullopt;
}

}  // namespace graspflow::cli
