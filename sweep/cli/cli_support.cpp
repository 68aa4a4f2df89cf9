// What the subcommands of the command line share (see cli_support.hpp).
#include "sweep/cli/cli_support.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <stdexcept>

#include "sweep/config/config.hpp"

namespace vibroshear::cli {

CLI::Validator number_rule(bool strictly_positive) {
    return CLI::Validator(
        [strictly_positive](std::string& text) -> std::string {
            char* end = nullptr;
            const double x = std::strtod(text.c_str(), &end);
            if (text.empty() || end == nullptr || *end != '\0') return "Value " + text + " is not a number";
            if (strictly_positive ? !(x > 0) : !(x >= 0))
                return "Value " + text + (strictly_positive ? " must be > 0" : " must be >= 0");
            return {};
        },
        strictly_positive ? "POSITIVE" : "NONNEGATIVE");
}

CLI::Validator existing_file() {
    return CLI::Validator(
        [](std::string& text) -> std::string {
            std::error_code ec;
            const auto st = std::filesystem::status(text, ec);
            if (!std::filesystem::exists(st)) return text + " does not exist";
            if (std::filesystem::is_directory(st)) return text + " is a directory, not a file";
            return {};
        },
        "FILE");
}

std::string nearest(const std::string& word, const std::vector<std::string>& names) {
    std::string best;
    std::size_t best_d = SIZE_MAX;
    for (const auto& n : names)
        if (const std::size_t d = vibroshear::edit_distance(word, n); d < best_d) best_d = d, best = n;
    const bool prefix = !best.empty() && word.size() >= 3 && best.rfind(word, 0) == 0;  // --thr for --threads
    return best_d <= std::max<std::size_t>(2, best.size() / 3) || prefix ? best : std::string();
}

std::string joined(const std::vector<std::string>& names, const std::string& sep) {
    std::string text;
    for (const auto& n : names) text += (text.empty() ? "" : sep) + n;
    return text;
}

std::vector<std::string> command_names(const CLI::App& app) {
    std::vector<std::string> names;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(sub->get_name());
    return names;
}

std::vector<std::string> option_names(const CLI::App& app) {
    std::vector<std::string> names;
    for (const CLI::Option* o : app.get_options()) {
        for (const auto& l : o->get_lnames()) names.push_back("--" + l);
        for (const auto& s : o->get_snames()) names.push_back("-" + s);
    }
    return names;
}

int command_line_error(CLI::App& app, const CLI::ParseError& e, int argc, char** argv) {
    const std::vector<std::string> commands = command_names(app);
    const std::vector<CLI::App*> parsed = app.get_subcommands();
    if (parsed.empty() && argc < 2) {
        std::cerr << app.help() << "\nvibroshear: a command is required: " << joined(commands) << "\n";
        return 1;
    }
    if (parsed.empty() && argv[1][0] != '-') {
        const std::string first = argv[1];
        const std::string near = nearest(first, commands);
        std::cerr << "vibroshear: unknown command \"" << first << "\""
                  << (near.empty() ? "" : " (did you mean \"" + near + "\"?)") << " (commands: " << joined(commands)
                  << ")\nvibroshear: run 'vibroshear help' for more information\n";
        return 1;
    }
    CLI::App& where = parsed.empty() ? app : *parsed.front();
    const std::string prefix = parsed.empty() ? "vibroshear: " : "vibroshear: " + where.get_name() + ": ";
    // The options given that the command does not know, in the order given (before the
    // mistake CLI11 names first, often "config is required" for "check --bogus").
    const std::vector<std::string> names = option_names(where);
    std::vector<std::string> unknown;
    for (int k = parsed.empty() ? 1 : 2; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "--") break;
        if (a.size() < 2 || a[0] != '-') continue;
        char* end = nullptr;
        std::strtod(a.c_str(), &end);
        if (end != nullptr && *end == '\0') continue;  // a negative number: an option's value
        const std::string name = a.rfind("--", 0) == 0 ? a.substr(0, a.find('=')) : a.substr(0, 2);
        if (std::find(names.begin(), names.end(), name) == names.end() &&
            std::find(unknown.begin(), unknown.end(), name) == unknown.end())
            unknown.push_back(name);
    }
    if (unknown.empty()) {
        std::cerr << prefix << e.what() << "\n";
    } else {
        for (const std::string& name : unknown) {
            const std::string near = nearest(name, names);
            std::cerr << prefix << "unknown option " << name
                      << (near.empty() ? " (options: " + joined(names) + ")" : " (did you mean " + near + "?)") << "\n";
        }
    }
    std::cerr << "vibroshear: run 'vibroshear help" << (parsed.empty() ? "" : " " + where.get_name())
              << "' for " << (parsed.empty() ? "the commands" : "its options") << "\n";
    return 1;
}

void check_output_path(const std::string& flag, const std::filesystem::path& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (path.empty()) throw std::invalid_argument(flag + ": the file name is empty");
    if (fs::is_directory(path, ec))
        throw std::invalid_argument(flag + " " + path.string() + " is a directory: give a file's name");
    const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    if (!fs::exists(parent, ec))
        throw std::invalid_argument(flag + " " + path.string() + ": its folder " + parent.string() +
                                    " does not exist (create it first)");
    if (!fs::is_directory(parent, ec))
        throw std::invalid_argument(flag + " " + path.string() + ": " + parent.string() + " is not a folder");
    const fs::path probe = parent / (path.filename().string() + ".probe." + std::to_string(::getpid()) + ".tmp");
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
    if (fd < 0)
        throw std::invalid_argument(flag + " " + path.string() + ": cannot create files in its folder " +
                                    parent.string() + ": " + std::strerror(errno));
    ::close(fd);
    ::unlink(probe.c_str());
}

}  // namespace vibroshear::cli
