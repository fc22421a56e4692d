// End to end on loopback: the real eddyd and eddy binaries (paths from
// CMake), as a user's shell would run them.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <functional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"

namespace {

using Clock = std::chrono::steady_clock;

// A child process with its stdout (and optionally stderr) on a pipe.
struct Child {
  pid_t pid = -1;
  int out_fd = -1;
};

Child Spawn(const std::vector<std::string>& argv, bool capture_stderr) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fds[1], capture_stderr ? STDERR_FILENO : STDOUT_FILENO);
    close(fds[0]);
    close(fds[1]);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  close(fds[1]);
  return {pid, fds[0]};
}

// Reads from fd until `done(text)` or EOF or the deadline.
std::string ReadUntil(int fd, Clock::time_point deadline,
                      const std::function<bool(const std::string&)>& done) {
  std::string text;
  char buffer[4096];
  while (Clock::now() < deadline && !done(text)) {
    pollfd p = {fd, POLLIN, 0};
    const int ms = static_cast<int>(
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count());
    if (poll(&p, 1, std::max(ms, 1)) <= 0) continue;
    const ssize_t n = read(fd, buffer, sizeof buffer);
    if (n <= 0) break;
    text.append(buffer, static_cast<size_t>(n));
  }
  return text;
}

// Waits for exit; kills the child and returns -1 on timeout.
int WaitExit(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return -1;
}

struct Ran {
  int code;
  std::string out;
};

// Runs `eddy args...` to completion (bounded by 60 s) and captures stdout.
Ran RunEddy(const std::string& server, std::vector<std::string> args) {
  args.insert(args.begin(), {EDDY_PATH, "--server", server});
  Child child = Spawn(args, /*capture_stderr=*/false);
  const std::string out = ReadUntil(child.out_fd, Clock::now() + std::chrono::seconds(60),
                                    [](const std::string&) { return false; });
  close(child.out_fd);
  return {WaitExit(child.pid, std::chrono::seconds(10)), out};
}

TEST(EndToEnd, EddydAndEddyOnLoopback) {
  Child server = Spawn({EDDYD_PATH, "--listen=127.0.0.1:0", "--threads=2"},
                       /*capture_stderr=*/true);
  ASSERT_GT(server.pid, 0);
  // eddyd logs "listening on 127.0.0.1:0 (port N)".
  const std::regex port_pattern("\\(port ([0-9]+)\\)");
  const std::string log =
      ReadUntil(server.out_fd, Clock::now() + std::chrono::seconds(20),
                [&](const std::string& text) { return std::regex_search(text, port_pattern); });
  std::smatch match;
  ASSERT_TRUE(std::regex_search(log, match, port_pattern)) << log;
  const std::string address = absl::StrCat("127.0.0.1:", match[1].str());

  Ran health = RunEddy(address, {"health"});
  EXPECT_EQ(health.code, 0);
  EXPECT_EQ(health.out, "SERVING\n");

  // id=$(eddy session create)
  Ran created = RunEddy(address, {"session", "create"});
  ASSERT_EQ(created.code, 0);
  ASSERT_TRUE(std::regex_match(created.out, std::regex("s-[0-9a-f]{12}\n"))) << created.out;
  const std::string id = created.out.substr(0, created.out.size() - 1);

  Ran watched = RunEddy(address, {"watch", id, "--frames", "3"});
  EXPECT_EQ(watched.code, 0);
  EXPECT_NE(watched.out.find("3 snapshots"), std::string::npos) << watched.out;

  Ran missing = RunEddy(address, {"session", "get", "s-000000000000"});
  EXPECT_EQ(missing.code, 69);

  ASSERT_EQ(kill(server.pid, SIGTERM), 0);
  EXPECT_EQ(WaitExit(server.pid, std::chrono::seconds(20)), 0) << "eddyd exits 0 on SIGTERM";
  close(server.out_fd);
}

}  // namespace
