// The texsal subcommands: one file each (src/cli/<name>.cpp). Each file registers its subcommand
// with TEXSAL_REGISTER_COMMAND, so adding a command touches no shared file. The factory creates
// the CLI11 subcommand and sets its callback; callbacks throw texsal::Error for user errors, which
// main() prints as one line on stderr with a non-zero exit.
#pragma once

#include <CLI/CLI.hpp>
#include <vector>

namespace texsal::cli {

using CommandFactory = void (*)(CLI::App& app);

struct CommandEntry {
  int order;  ///< position in --help (lower first)
  CommandFactory factory;
};

/// All registered commands (filled by static registration before main runs).
std::vector<CommandEntry>& command_registry();

/// The network commands of a build with LibTorch run in `texsal-nn`, installed beside `texsal`
/// (which does not link LibTorch: its start-up costs about 0.4 s per process). In `texsal`,
/// replaces this process by `texsal-nn` with the same arguments. Throws Error when this build
/// has no LibTorch, or `texsal-nn` cannot be started. In `texsal-nn` it is never called.
[[noreturn]] void run_network_binary(const char* command);

struct CommandRegistration {
  CommandRegistration(int order, CommandFactory factory) {
    command_registry().push_back({order, factory});
  }
};

}  // namespace texsal::cli

#define TEXSAL_CLI_CONCAT_INNER(a, b) a##b
#define TEXSAL_CLI_CONCAT(a, b) TEXSAL_CLI_CONCAT_INNER(a, b)
/// TEXSAL_REGISTER_COMMAND(30, add_export_command): registers a factory at file scope.
#define TEXSAL_REGISTER_COMMAND(order, factory)                                               \
  static const ::texsal::cli::CommandRegistration TEXSAL_CLI_CONCAT(kRegistration, __LINE__)( \
      order, factory)
