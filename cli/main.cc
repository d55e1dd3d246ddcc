// posebridge: the command-line entry point. See cli/cli.h.
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "cli/cli.h"

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    return pb::cli::Run(args, std::cout, std::cerr);
  } catch (const std::exception& e) {
    // Libraries never throw; this catches std::bad_alloc and the like.
    std::cerr << "posebridge: internal error: " << e.what() << '\n';
    return 1;
  }
}
