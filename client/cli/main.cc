// eddy: the command-line client of eddyd. See client/cli/cli.h and
// `eddy help`.

#include <iostream>
#include <string>
#include <vector>

#include "client/cli/cli.h"

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return eddy::cli::RunCli(args, std::cout, std::cerr);
}
