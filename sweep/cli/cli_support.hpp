// What the subcommands of the command line share: option checks whose messages say the
// rule, the did-you-mean of commands and options, the report of a command-line mistake
// (exit 1), and the check of an output path before anything runs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace vibroshear::cli {

// Option checks whose messages say the rule, not a range of 309 digits: a number > 0
// (strictly_positive) or >= 0.
CLI::Validator number_rule(bool strictly_positive);
// An input file that must exist: "nope.json does not exist" (CLI11 prefixes the argument's name).
CLI::Validator existing_file();

// The name of `names` nearest to `word`, when near enough to be a typo of it; else empty.
std::string nearest(const std::string& word, const std::vector<std::string>& names);
std::string joined(const std::vector<std::string>& names, const std::string& sep = ", ");
// The subcommands' names, in the order of the help.
std::vector<std::string> command_names(const CLI::App& app);
// A subcommand's option names as typed: "--threads", "-h".
std::vector<std::string> option_names(const CLI::App& app);

// A command-line mistake: exit 1, every line prefixed, with a did-you-mean for a mistyped
// option or command. Returns the exit status.
int command_line_error(CLI::App& app, const CLI::ParseError& e, int argc, char** argv);

// An output path refused before anything runs (std::invalid_argument, exit 1): a directory,
// in a folder that does not exist, is not a folder or cannot be written (a file created
// and removed there: root passes every permission check, a read-only file system does not).
void check_output_path(const std::string& flag, const std::filesystem::path& path);

}  // namespace vibroshear::cli
