// tests/helpers/run_cli.h: runs the posebridge CLI in-process, the way the
// `posebridge` executable does, and keeps its exit code and both streams.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "cli/cli.h"

namespace pb::testing {

struct RunResult {
  int code;
  std::string out, err;
};

inline RunResult RunCli(const std::vector<std::string>& argv) {
  std::ostringstream out, err;
  const int code = cli::Run(argv, out, err);
  return {code, out.str(), err.str()};
}

}  // namespace pb::testing
