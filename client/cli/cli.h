// RunCli: the eddy command-line client as a function, so tests can run any
// command in-process and inspect its output and exit code.
//
//   eddy [--server HOST:PORT] [--timeout SECONDS] [--json] COMMAND [args]
//
// Example:
//   std::ostringstream out, err;
//   int code = eddy::cli::RunCli({"--server", "127.0.0.1:50051", "health"}, out, err);

#ifndef EDDY_CLIENT_CLI_CLI_H_
#define EDDY_CLIENT_CLI_CLI_H_

#include <ostream>
#include <string>
#include <vector>

namespace eddy::cli {

// Runs one eddy command line (`args` excludes the program name) and returns
// its exit code: 0 ok, 1 local failure, 2 usage error, 64 + gRPC code for a
// failed RPC. Live status lines are shown only when `err` is std::cerr and
// stderr is a terminal.
int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace eddy::cli

#endif  // EDDY_CLIENT_CLI_CLI_H_
