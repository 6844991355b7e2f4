// lensmap CLI — a bad command line in lensmap's own words: CLI11's parse errors reworded as
// `lensmap ERROR: <command> : ...` with "did you mean" for a mistyped subcommand or option.
#pragma once

#include <CLI/CLI.hpp>

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace lensmap::cli {

// The optimal-string-alignment Damerau-Levenshtein distance: insertions, deletions,
// substitutions and transpositions of neighbours each count 1 ("rendr" to "render": 1).
std::size_t EditDistance(std::string_view a, std::string_view b);

// The candidates `word` may have meant, best first (at most three): those within an edit
// distance of 2 (1 for a word of up to 3 letters; never the whole word), and those `word` is a
// prefix of (2 letters or more). Leading dashes are compared like letters.
std::vector<std::string> CloseMatches(std::string_view word,
                                      const std::vector<std::string>& candidates);

// " (did you mean X?)", " (did you mean X or Y?)", or "" when nothing is close.
std::string DidYouMean(std::string_view word, const std::vector<std::string>& candidates);

// The command a parse error belongs to, as the subcommands name themselves in their messages
// ("render", "farm slurm"; "lensmap" before any subcommand).
std::string CommandOf(const CLI::App& app);

// Prints `e`, which parsing `argv` threw, as lensmap's error (the command, what is wrong, what
// was meant) and returns kExitUsage.
int ReportParseError(const CLI::App& app, const CLI::ParseError& e, int argc,
                     const char* const* argv);

}  // namespace lensmap::cli
