// The command line's own messages: checks of option values and the words it does not know, in
// the project's terms. CLI11 puts the option's name first, so a check says the rest:
// "--grasps-per-object: 0 is not a positive integer", not CLI11's "Value 0 not in range 0.000000
// to 1797...". Every option check of tools/graspflow is one of these (check_option_values
// refuses CLI11's own when the command line is built).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace graspflow::cli {

// For integer options (check_option_values refuses them on others).
extern const CLI::Validator PositiveInteger;                      // 1, 2, ...
extern const CLI::Validator NonNegativeInteger;                   // 0, 1, ...
CLI::Validator IntegerRange(std::int64_t min, std::int64_t max);  // min..max, inclusive
// For floating-point options (check_option_values refuses them on integer ones).
extern const CLI::Validator PositiveNumber;     // > 0
extern const CLI::Validator NonNegativeNumber;  // >= 0
// Paths.
extern const CLI::Validator ExistingFile;       // a file (or anything not a folder)
extern const CLI::Validator ExistingDirectory;  // a folder
// One of `names` (a close one is suggested): "'vea' is not one of antipodal, vae; did you mean
// 'vae'?".
CLI::Validator OneOf(std::vector<std::string> names);

// The name of `known` closest to `word` by a few edits (a typo: a letter missing, extra, wrong or
// two swapped), or `word`'s only completion among `known`; "" when none is close.
std::string closest_name(const std::string& word, const std::vector<std::string>& known);
// "'word' is not a <what> (<whats>: a, b, c); did you mean 'b'?" (the suggestion when one is
// close): for names a command checks itself (graspflow config NAME).
std::string not_one_of(const std::string& word, const std::string& what,
                       const std::vector<std::string>& known);

// Run on the whole command tree before parsing (main.cc). Every integer option's text must be
// decimal digits (a leading '-' for signed options) within the type, every floating-point
// option's a finite number: CLI11 2.1 reads integers with strtoll in base 0 (clamping beyond 64
// bits, wrapping "-1" into unsigned, reading "010" as octal) and takes "inf" and "nan". Throws
// std::logic_error for one of CLI11's own checks (their messages are CLI11's), or an integer check
// on a floating-point option (and the reverse): a mistake in a cmd_*.cc, found by any run.
void check_option_values(CLI::App& app);

// After a failed parse of `app` (the root), the message in graspflow's words, or std::nullopt to
// keep CLI11's: the first word the command line did not take, a missing command or argument, an
// integer too large for its option (CLI11: "Could not convert: --width = 99999999999").
//   graspflow: 'lable' is not a command (commands: objects, label, ...); did you mean 'label'?
//   graspflow perf: give a command (commands: label, render, sample, stability)
//   graspflow config: give the name (One of: bench, label, ...)
//   graspflow label: unknown option '--grasp-per-object'; did you mean '--grasps-per-object'?
//   graspflow label: unexpected argument 'extra' (label takes only options)
//   --width: 99999999999 is not an integer from -2147483648 to 2147483647
std::optional<std::string> usage_message(const CLI::App& app, const CLI::ParseError& error);

}  // namespace graspflow::cli
