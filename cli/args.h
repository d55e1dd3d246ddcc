// cli/args.h: a small, strict command-line parser for the subcommands.
//
// Each subcommand declares the options it takes; anything else is a usage
// error that names the option and the command. Options are `--name VALUE`
// or `--name=VALUE`; flags take no value. Positional arguments are kept in
// order.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/result.h"

namespace pb::cli {

struct OptionSpec {
  std::set<std::string> with_value;  // "--skeleton", ...
  std::set<std::string> flags;       // "--json", ...
  size_t max_positional = 0;
};

class Args {
 public:
  static Result<Args> Parse(const std::string& command, const std::vector<std::string>& argv,
                            const OptionSpec& spec);

  bool Has(const std::string& name) const { return values_.count(name) != 0; }
  std::optional<std::string> Get(const std::string& name) const;
  std::string GetOr(const std::string& name, const std::string& fallback) const;
  // Parses a finite double; kInvalidArgument naming the option otherwise.
  Result<std::optional<double>> GetDouble(const std::string& name) const;
  Result<std::optional<int64_t>> GetInt(const std::string& name) const;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  std::string command_;
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
};

// Parses "1.5,2,3.25" into finite doubles.
Result<std::vector<double>> ParseDoubleList(const std::string& option, const std::string& text);

}  // namespace pb::cli
