// A command's options, declared once as rows of a table: each row names the option, the value
// it sets, its valid values and its help. The table parses the command line (CLI11: --name
// VALUE and --name=VALUE), validates every value (a bad one is a UsageError naming the option
// and, for a choice, listing the valid names), and prints --help from the same rows, so the
// help cannot drift from what is parsed.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace convexstitch::cli {

// The text around the option rows in --help: the usage line, the paragraphs before the rows and
// the paragraphs after them (exit codes, output format).
struct CommandText {
  std::string name;  // The command: "stitch".
  std::string usage;
  std::string description;
  std::string footer;
};

// Bounds of a numeric option; the error names them ("--threads: must be >= 1, got '0'").
struct NumberRange {
  std::optional<double> min;
  std::optional<double> max;
  bool min_inclusive = true;
  std::string unit;  // Appended to the bound in errors: " (MB)".
};

inline NumberRange AtLeast(double min, std::string unit = "") {
  NumberRange range;
  range.min = min;
  range.unit = std::move(unit);
  return range;
}
inline NumberRange Above(double min) {
  NumberRange range;
  range.min = min;
  range.min_inclusive = false;
  return range;
}
inline NumberRange Between(double min, double max) {
  NumberRange range;
  range.min = min;
  range.max = max;
  return range;
}

// Every name of an enum, in enumerator order: to_string(0), to_string(1), ... up to the first
// "unknown" (every public enum of the library is a plain sequence from 0 whose XToString
// returns "unknown" past its end; tests/api/enum_names_test.cc checks it).
template <typename Enum>
std::vector<std::string> EnumNames(std::string_view (*to_string)(Enum)) {
  std::vector<std::string> names;
  for (int i = 0;; ++i) {
    const std::string_view name = to_string(static_cast<Enum>(i));
    if (name == "unknown") return names;
    names.emplace_back(name);
  }
}

// "convexstitch VERSION\n" (FullVersion: the release and `git describe`), for --version.
std::string VersionLine();

class OptionTable {
 public:
  explicit OptionTable(CommandText text);
  ~OptionTable();
  OptionTable(const OptionTable&) = delete;
  OptionTable& operator=(const OptionTable&) = delete;

  // Rows. `names` is "--name" or "-o,--output"; `description` is the help text ('\n' breaks a
  // line; long lines are wrapped). A repeated option is applied each time: the last one wins.
  void Flag(const std::string& names, bool* value, const std::string& description);
  // An on/off pair ("--crop" and "--no-crop"): the last of them on the command line wins and
  // `apply` gets true for `on`, false for `off` (after every other row is applied), so a
  // default taken from elsewhere (a project file) can be switched either way. The help shows
  // both names on one row.
  void Switch(const std::string& on,
              const std::string& off,
              std::function<void(bool)> apply,
              const std::string& description);
  void Switch(const std::string& on,
              const std::string& off,
              bool* value,
              const std::string& description);
  void Action(const std::string& names,
              std::function<void()> apply,
              const std::string& description);
  void Text(const std::string& names,
            std::string* value,
            const std::string& value_name,
            const std::string& description);
  // A text value checked and applied by `apply`, which throws UsageError with the reason
  // (the error then reads "--name: reason").
  void Custom(const std::string& names,
              std::function<void(const std::string&)> apply,
              const std::string& value_name,
              const std::string& description);
  // A finite number (std::from_chars) within `range`.
  void Real(const std::string& names,
            double* value,
            NumberRange range,
            const std::string& value_name,
            const std::string& description);
  // An integer within `range`, stored into any integer type.
  template <typename Int>
  void Integer(const std::string& names,
               Int* value,
               NumberRange range,
               const std::string& value_name,
               const std::string& description) {
    IntegerRow(
        names, [value](long long v) { *value = static_cast<Int>(v); },
        [](long long v) { return std::in_range<Int>(v); }, range, value_name, description);
  }
  // One of `valid`; the help lists them ("a (default) | b | c") followed by `description`,
  // which starts with its own separator (": ...", " (...)", "\n...") or is empty.
  void Choice(const std::string& names,
              std::vector<std::string> valid,
              const std::string& default_name,
              std::function<void(const std::string&)> apply,
              const std::string& description,
              const std::string& value_name = "NAME");
  // An enum option named by the library's XToString / XFromString; the default is *value.
  template <typename Enum>
  void EnumChoice(const std::string& names,
                  Enum* value,
                  std::string_view (*to_string)(Enum),
                  bool (*from_string)(std::string_view, Enum*),
                  const std::string& description) {
    Choice(
        names, EnumNames(to_string), std::string(to_string(*value)),
        [value, from_string](const std::string& name) { from_string(name, value); }, description);
  }
  // An option with one or more values: every argument after it up to the next option
  // (--name A B C); repeated, the values add up.
  void List(const std::string& names,
            std::vector<std::string>* values,
            const std::string& value_name,
            const std::string& description);
  // The positional arguments, in order (they may come between options).
  void Positionals(const std::string& name, std::vector<std::string>* values);

  // Prints the help on stdout if `args` has -h or --help anywhere (even as another option's
  // value, as the hand-written parsers did) and returns true; likewise the version line
  // (VersionLine) for --version.
  bool PrintHelpIfAsked(const std::vector<std::string>& args) const;
  // Parses and applies `args`; throws UsageError ("unknown option --x", "--seed: must be >= 0,
  // got '-1'", ...).
  void Parse(const std::vector<std::string>& args);
  std::string Help() const;

  // The rows' long options ("--blend"), in the order they were added, and whether each takes a
  // value (false for flags); without --help and --version. For callers that build a command
  // line from other names (the Python package's keyword options).
  struct LongOption {
    std::string name;
    bool takes_value = true;
  };
  std::vector<LongOption> LongOptions() const;

 private:
  void IntegerRow(const std::string& names,
                  std::function<void(long long)> apply,
                  std::function<bool(long long)> fits,  // In the range of the stored type.
                  NumberRange range,
                  const std::string& value_name,
                  const std::string& description);

  struct SwitchRow {
    CLI::Option* option = nullptr;
    std::shared_ptr<bool> value;  // What CLI11 parsed: the last of on (true) / off (false).
    std::function<void(bool)> apply;
  };

  std::unique_ptr<CLI::App> app_;
  std::vector<SwitchRow> switches_;
};

}  // namespace convexstitch::cli
