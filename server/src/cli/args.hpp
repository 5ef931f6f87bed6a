// Command-line parsing for the pss subcommands: `--key value` options, `--flag` switches and
// repeatable options, each validated with a one-line message that names the option.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "pss/predictor/types.hpp"

namespace pss::cli {

struct OptionSpec {
  std::string name;        // without the leading dashes
  std::string value_name;  // empty for a switch
  std::string help;
  bool repeatable = false;
};

// Options that contradict each other: `pss` exits 2 for it (1 for other bad input).
class UsageError : public Error {
 public:
  using Error::Error;
};

class Args {
 public:
  // Parses argv (after the subcommand). Throws pss::Error on unknown options, missing values or
  // repeated non-repeatable options. `help()` is true when --help was given.
  Args(const std::vector<OptionSpec>& specs, int argc, char** argv);

  bool help() const { return help_; }
  bool has(const std::string& name) const { return values_.contains(name); }
  bool flag(const std::string& name) const { return has(name); }

  std::string string(const std::string& name) const;  // required
  std::string string_or(const std::string& name, const std::string& fallback) const;
  std::vector<std::string> all(const std::string& name) const;

  double number(const std::string& name) const;  // required, finite
  double number_or(const std::string& name, double fallback) const;
  long integer_or(const std::string& name, long fallback, long lo, long hi) const;

 private:
  std::map<std::string, std::vector<std::string>> values_;
  bool help_ = false;
};

// Usage text: "usage: pss NAME ARGS\n\nSUMMARY\n\noptions:\n  --x V  help..."
std::string usage(const std::string& command, const std::string& synopsis,
                  const std::string& summary, const std::vector<OptionSpec>& specs);

// Parsing helpers, each throwing pss::Error "--option: ..." on bad input.
double parse_number(const std::string& text, const std::string& what);
std::vector<double> parse_numbers(const std::string& text, std::size_t count,
                                  const std::string& what);
Pose2 parse_pose(const std::string& text, const std::string& what);  // X,Y,THETA

}  // namespace pss::cli
