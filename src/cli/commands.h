// The texsal subcommands: one file each, registered on the CLI11 app by main.cpp.
// Each add_* function creates its subcommand and sets its callback; callbacks throw texsal::Error
// for user errors, which main() prints as one line on stderr with a non-zero exit.
#pragma once

#include <CLI/CLI.hpp>

namespace texsal::cli {

void add_info_command(CLI::App& app);
void add_prepare_command(CLI::App& app);
void add_export_command(CLI::App& app);

}  // namespace texsal::cli
