// lensmap CLI — the --help pages: options in groups (output, quality, glass, near field, glTF,
// frames, ...), each with its default, type names such as N, WxH or half|float instead of
// CLI11's "INT:INT in [1 - 65536]", descriptions wrapped to 100 columns.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

namespace lensmap::cli {

// What `command`'s options are to show (before its Setup adds them): every option's default
// captured, for the help page.
void PrepareHelp(CLI::App& command);

// After its Setup: sorts `command`'s options (and its subcommands') into their groups and
// gives them the help formatter. `path` is the command's name as its messages give it
// ("render", "farm slurm").
void ArrangeHelp(CLI::App& command, const std::string& path);

// The formatter of lensmap's help pages (the top level's too).
std::shared_ptr<CLI::Formatter> HelpFormatter();

// The type name an option shows: its own (N, WxH, FILE, ...), CLI11's generic ones renamed
// (INT: N, FLOAT: X, TEXT: VALUE) and validators' descriptions left out, but for a choice
// among names ("half|float").
std::string ShownTypeName(const CLI::Option& option);

}  // namespace lensmap::cli
