#include "cli/args.h"

#include <charconv>
#include <cmath>

namespace pb::cli {
namespace {

bool ToDouble(const std::string& s, double* out) {
  if (s.empty()) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(*out);
}

}  // namespace

Result<Args> Args::Parse(const std::string& command, const std::vector<std::string>& argv,
                         const OptionSpec& spec) {
  Args a;
  a.command_ = command;
  auto usage = [&](const std::string& m) {
    return Fail(ErrorCode::kInvalidArgument,
                m + " (see: posebridge " + command + " --help)");
  };
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& arg = argv[i];
    if (arg.size() > 2 && arg.rfind("--", 0) == 0) {
      std::string name = arg, value;
      bool inline_value = false;
      if (auto eq = arg.find('='); eq != std::string::npos) {
        name = arg.substr(0, eq);
        value = arg.substr(eq + 1);
        inline_value = true;
      }
      if (spec.flags.count(name)) {
        if (inline_value) return usage("option " + name + " takes no value");
        a.values_[name] = "";
      } else if (spec.with_value.count(name)) {
        if (!inline_value) {
          if (i + 1 >= argv.size()) return usage("option " + name + " needs a value");
          value = argv[++i];
        }
        a.values_[name] = value;
      } else {
        return usage("unknown option " + name + " for '" + command + "'");
      }
    } else if (arg == "-o") {
      if (!spec.with_value.count("-o")) return usage("unknown option -o for '" + command + "'");
      if (i + 1 >= argv.size()) return usage("option -o needs a value");
      a.values_["-o"] = argv[++i];
    } else if (!arg.empty() && arg[0] == '-' && arg != "-") {
      return usage("unknown option " + arg + " for '" + command + "'");
    } else {
      if (a.positional_.size() >= spec.max_positional) {
        return usage("unexpected argument '" + arg + "'");
      }
      a.positional_.push_back(arg);
    }
  }
  return a;
}

std::optional<std::string> Args::Get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::string Args::GetOr(const std::string& name, const std::string& fallback) const {
  return Get(name).value_or(fallback);
}

Result<std::optional<double>> Args::GetDouble(const std::string& name) const {
  auto v = Get(name);
  if (!v) return std::optional<double>();
  double d = 0;
  if (!ToDouble(*v, &d)) {
    return Fail(ErrorCode::kInvalidArgument,
                "option " + name + ": '" + *v + "' is not a number");
  }
  return std::optional<double>(d);
}

Result<std::optional<int64_t>> Args::GetInt(const std::string& name) const {
  auto v = Get(name);
  if (!v) return std::optional<int64_t>();
  int64_t n = 0;
  auto [p, ec] = std::from_chars(v->data(), v->data() + v->size(), n);
  if (v->empty() || ec != std::errc() || p != v->data() + v->size()) {
    return Fail(ErrorCode::kInvalidArgument,
                "option " + name + ": '" + *v + "' is not an integer");
  }
  return std::optional<int64_t>(n);
}

Result<std::vector<double>> ParseDoubleList(const std::string& option, const std::string& text) {
  std::vector<double> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    double d = 0;
    if (!ToDouble(item, &d)) {
      return Fail(ErrorCode::kInvalidArgument,
                  "option " + option + ": '" + item + "' is not a number");
    }
    out.push_back(d);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace pb::cli
