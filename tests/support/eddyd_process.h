// EddydProcess: the real eddyd binary as a child process on 127.0.0.1 at a
// free port, for tests that need the whole process (signals, exit codes).

#ifndef EDDY_TESTS_SUPPORT_EDDYD_PROCESS_H_
#define EDDY_TESTS_SUPPORT_EDDYD_PROCESS_H_

#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include "tests/support/child_process.h"

namespace eddy::testing {

// The exit status of a finished child: its exit code, 128 + signal when a
// signal ended it, or -1 when it had not exited.
int ExitCode(int wait_status);

class EddydProcess {
 public:
  // Starts `binary --listen=127.0.0.1:0 extra_args...` and waits (up to
  // 30 s) for its "listening ... (port N)" log line.
  // `wrapper` runs first with the eddyd command line as its arguments
  // (e.g. {"prlimit", "--fsize=100000"}).
  EddydProcess(const std::string& binary, const std::vector<std::string>& extra_args,
               const std::vector<std::string>& wrapper = {});

  // "127.0.0.1:N"; empty if eddyd did not start.
  const std::string& address() const { return address_; }
  pid_t pid() const { return child_.pid(); }
  std::string log() const { return child_.Stderr(); }

  // Sends SIGTERM; how long the process took to exit and its ExitCode.
  std::pair<std::chrono::steady_clock::duration, int> Terminate();
  // SIGKILL, and waits for the process to be gone.
  void Kill();

 private:
  Child child_;
  std::string address_;
};

}  // namespace eddy::testing

#endif  // EDDY_TESTS_SUPPORT_EDDYD_PROCESS_H_
