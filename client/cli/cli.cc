#include "client/cli/cli.h"

#include <unistd.h>

#include <cstdlib>
#include <iostream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "client/cli/commands.h"

namespace eddy::cli {
namespace {

struct CommandEntry {
  std::vector<std::string> words;  // "session", "create"
  const char* summary;
  int (*run)(CommandContext&, const Args&);
};

const std::vector<CommandEntry>& Commands() {
  static const std::vector<CommandEntry> commands = {
      {{"health"}, "check the server's grpc.health.v1 status (exit 0 if SERVING)", RunHealth},
      {{"session", "create"}, "create a session; prints its id", RunSessionCreate},
      {{"session", "list"}, "list sessions", RunSessionList},
      {{"session", "get"}, "show a session", RunSessionGet},
      {{"session", "update"}, "change run state, rate, dt or field", RunSessionUpdate},
      {{"session", "step"}, "run N steps now", RunSessionStep},
      {{"session", "pause"}, "pause a session", RunSessionPause},
      {{"session", "resume"}, "resume a session", RunSessionResume},
      {{"session", "delete"}, "delete a session", RunSessionDelete},
      {{"watch"}, "stream a session's snapshots; --out records them", RunWatch},
      {{"render"}, "draw particle trails from a session's stream into a PNG", RunRender},
      {{"sample", "noise"}, "sample gradient noise / fBm on a grid or at points", RunSampleNoise},
      {{"sample", "velocity"}, "sample a velocity field on a grid or at points", RunSampleVelocity},
      {{"lic"}, "render a line integral convolution PNG of a field", RunLic},
      {{"converge"}, "run an integrator convergence study; --plot draws it", RunConverge},
      {{"gallery"}, "make the lecture's figures and an index.html of them and their commands",
       RunGallery},
  };
  return commands;
}

constexpr const char* kUsage = "eddy [--server HOST:PORT] [--timeout SECONDS] [--json] COMMAND ...";

std::string MainHelp() {
  std::string help = absl::StrCat(
      "usage: ", kUsage,
      "\n\neddy is the command-line client of eddyd, the eddy simulation server.\n"
      "Output is human-readable; --json prints protobuf JSON (one object per line).\n\n"
      "commands:\n");
  size_t width = 0;
  for (const CommandEntry& c : Commands())
    width = std::max(width, absl::StrJoin(c.words, " ").size());
  for (const CommandEntry& c : Commands()) {
    const std::string name = absl::StrJoin(c.words, " ");
    absl::StrAppend(&help, "  ", name, std::string(width - name.size() + 2, ' '), c.summary, "\n");
  }
  GlobalOptions unused;
  FlagSet globals(kUsage, "");
  AddGlobalFlags(globals, &unused);
  std::string flags = globals.Help();
  flags = flags.substr(flags.find("flags:"));
  absl::StrAppend(&help, "\nglobal ", flags,
                  "\nexit codes: 0 ok, 1 local failure (file I/O, not SERVING), 2 usage error,\n"
                  "64 + gRPC status code when an RPC fails (NOT_FOUND 69, UNAVAILABLE 78, ...).\n"
                  "Run 'eddy COMMAND --help' for a command's flags and their defaults.\n");
  return help;
}

}  // namespace

int RunCli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  GlobalOptions globals;
  // An empty $EDDY_SERVER counts as unset; a blank one is rejected with the
  // other global options (ValidateGlobals).
  if (const char* env = std::getenv("EDDY_SERVER"); env != nullptr && *env != '\0') {
    globals.server = env;
    globals.server_origin = "$EDDY_SERVER";
  } else {
    globals.server = "localhost:50051";
  }
  FlagSet global_flags(kUsage, "");
  AddGlobalFlags(global_flags, &globals);
  std::vector<std::string> rest;
  absl::Status parsed = global_flags.Parse(args, &rest, /*stop_at_positional=*/true);
  if (!parsed.ok()) {
    err << "eddy: " << parsed.message() << "\nusage: " << kUsage
        << "\nRun 'eddy help' for the commands.\n";
    return kExitUsage;
  }
  if (global_flags.IsSet("server")) globals.server_origin = "--server";
  if (global_flags.help_requested() || rest.empty() || rest[0] == "help") {
    if (rest.size() > 1 && rest[0] == "help") {
      // "eddy help session create" = "eddy session create --help".
      std::vector<std::string> again(rest.begin() + 1, rest.end());
      again.push_back("--help");
      return RunCli(again, out, err);
    }
    if (rest.empty() && !global_flags.help_requested()) {
      err << MainHelp();
      return kExitUsage;
    }
    out << MainHelp();
    return kExitOk;
  }
  const bool interactive = &err == &std::cerr && isatty(STDERR_FILENO);
  CommandContext ctx(globals, out, err, interactive);

  // The longest command whose words prefix the arguments.
  const CommandEntry* best = nullptr;
  for (const CommandEntry& c : Commands()) {
    if (c.words.size() > rest.size()) continue;
    if (!std::equal(c.words.begin(), c.words.end(), rest.begin())) continue;
    if (best == nullptr || c.words.size() > best->words.size()) best = &c;
  }
  if (best == nullptr) {
    std::vector<std::string> group;
    for (const CommandEntry& c : Commands()) {
      if (c.words.size() > 1 && c.words[0] == rest[0]) group.push_back(c.words[1]);
    }
    if (!group.empty()) {
      err << "eddy " << rest[0] << ": "
          << (rest.size() > 1 ? absl::StrCat("unknown subcommand '", rest[1], "'")
                              : std::string("missing a subcommand"))
          << "; expected one of " << absl::StrJoin(group, ", ") << "\nusage: eddy " << rest[0]
          << " " << absl::StrJoin(group, "|") << " ...\n";
    } else {
      err << "eddy: unknown command '" << rest[0] << "'\nRun 'eddy help' for the commands.\n";
    }
    return kExitUsage;
  }
  const Args command_args(rest.begin() + static_cast<long>(best->words.size()), rest.end());
  return best->run(ctx, command_args);
}

}  // namespace eddy::cli
