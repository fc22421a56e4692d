#include "tests/support/eddyd_process.h"

#include <signal.h>
#include <sys/wait.h>

#include <regex>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/support/wait_for.h"

namespace eddy::testing {

int ExitCode(int wait_status) {
  if (wait_status < 0) return -1;
  if (WIFEXITED(wait_status)) return WEXITSTATUS(wait_status);
  if (WIFSIGNALED(wait_status)) return 128 + WTERMSIG(wait_status);
  return -1;
}

namespace {

std::vector<std::string> EddydArgv(const std::string& binary,
                                   const std::vector<std::string>& extra_args,
                                   const std::vector<std::string>& wrapper) {
  std::vector<std::string> argv = wrapper;
  argv.push_back(binary);
  argv.push_back("--listen=127.0.0.1:0");
  argv.insert(argv.end(), extra_args.begin(), extra_args.end());
  return argv;
}

}  // namespace

EddydProcess::EddydProcess(const std::string& binary, const std::vector<std::string>& extra_args,
                           const std::vector<std::string>& wrapper)
    : child_(EddydArgv(binary, extra_args, wrapper)) {
  const std::regex port_pattern("\\(port ([0-9]+)\\)");
  std::smatch match;
  std::string text;
  const bool listening = WaitFor(
      [&] {
        text = child_.Stderr();
        return std::regex_search(text, match, port_pattern);
      },
      std::chrono::seconds(30));
  EXPECT_TRUE(listening) << "eddyd did not start:\n" << text;
  if (listening) address_ = absl::StrCat("127.0.0.1:", match[1].str());
}

std::pair<std::chrono::steady_clock::duration, int> EddydProcess::Terminate() {
  const auto start = std::chrono::steady_clock::now();
  child_.Signal(SIGTERM);
  const int status = child_.Wait(std::chrono::seconds(60));
  return {std::chrono::steady_clock::now() - start, ExitCode(status)};
}

void EddydProcess::Kill() {
  child_.Signal(SIGKILL);
  EXPECT_NE(child_.Wait(std::chrono::seconds(60)), -1);
}

}  // namespace eddy::testing
