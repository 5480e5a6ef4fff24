#pragma once
// Subcommand registry of the `softdeca` program. Adding a command is one file (cmd_NAME.cpp with
// a register function) plus one line in commands.cpp.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

namespace softdeca::cli {

/// What a command's callback returns: the process exit code (core/error.hpp ExitCode).
using Run = std::function<int()>;

/// Context handed to each register function.
struct Registrar {
  CLI::App& app;
  /// Register a subcommand; `run` is called after parsing. Returns the subcommand so the
  /// register function can add options to it.
  CLI::App* add(const std::string& name, const std::string& help, Run run);
};

/// Arguments CLI11 left over for the running command (e.g. PETSc options like -snes_monitor);
/// valid inside Run for commands that allow_extras().
const std::vector<std::string>& extra_args();

void register_all(Registrar& r);

}  // namespace softdeca::cli
