// cli/commands.h — each subcommand registers its flags on the app and, when chosen, leaves the function
// that runs it in `run`. Flags become plain option structs here; nothing below the CLI parses strings.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace phongrt::cli {

using Runner = std::function<int()>;

void add_render_command(CLI::App& app, Runner& run);
void add_compare_command(CLI::App& app, Runner& run);
void add_info_command(CLI::App& app, Runner& run);
void add_study_command(CLI::App& app, Runner& run);

}  // namespace phongrt::cli
