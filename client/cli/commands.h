// The eddy commands. Each takes the arguments after its own name (flags and
// operands), parses its own flags with ctx.ParseFlags, and returns the exit
// code (see command.h).

#ifndef EDDY_CLIENT_CLI_COMMANDS_H_
#define EDDY_CLIENT_CLI_COMMANDS_H_

#include <string>
#include <vector>

#include "client/cli/command.h"

namespace eddy::cli {

using Args = std::vector<std::string>;

int RunHealth(CommandContext& ctx, const Args& args);  // health_command.cc

int RunSessionCreate(CommandContext& ctx, const Args& args);  // session_commands.cc
int RunSessionList(CommandContext& ctx, const Args& args);
int RunSessionGet(CommandContext& ctx, const Args& args);
int RunSessionUpdate(CommandContext& ctx, const Args& args);
int RunSessionStep(CommandContext& ctx, const Args& args);
int RunSessionPause(CommandContext& ctx, const Args& args);
int RunSessionResume(CommandContext& ctx, const Args& args);
int RunSessionDelete(CommandContext& ctx, const Args& args);

int RunWatch(CommandContext& ctx, const Args& args);   // watch_command.cc
int RunRender(CommandContext& ctx, const Args& args);  // render_command.cc

int RunSampleNoise(CommandContext& ctx, const Args& args);  // sample_commands.cc
int RunSampleVelocity(CommandContext& ctx, const Args& args);
int RunLic(CommandContext& ctx, const Args& args);  // lic_command.cc

int RunConverge(CommandContext& ctx, const Args& args);  // study_command.cc

int RunGallery(CommandContext& ctx, const Args& args);  // gallery_command.cc

}  // namespace eddy::cli

#endif  // EDDY_CLIENT_CLI_COMMANDS_H_
