// Helpers of the end-to-end tests that run the real executable (tests/test_sweep_*.cpp,
// tests/test_faults_*.cpp, tests/test_distributed.cpp, tests/test_rewindow.cpp): spawn
// it, wait, read what it printed, derive configs from configs/tiny.json, and compare
// results files dataset by dataset.
#pragma once

#include <doctest/doctest.h>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sweep/io/h5.hpp"

namespace vibroshear::testing {

inline const std::filesystem::path source_dir = VIBROSHEAR_SOURCE_DIR;
inline const std::filesystem::path executable = std::filesystem::path(VIBROSHEAR_BINARY_DIR) / "vibroshear";

// The shell command that runs a module of the Python package from this checkout:
// "PYTHONPATH=<source>/tools <python> -m vibroshear.<module>" (docs/python.md).
inline std::string python_module(const std::string& module) {
    return "PYTHONPATH=" + (source_dir / "tools").string() + " " + VIBROSHEAR_PYTHON + " -m vibroshear." + module;
}

// A fresh, empty folder build/tests/scratch/<name>.
inline std::filesystem::path scratch_folder(const std::string& name) {
    const std::filesystem::path dir = std::filesystem::path(VIBROSHEAR_BINARY_DIR) / "tests" / "scratch" / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

struct Run {
    int status = 0;   // exit status, or -signal
    std::string err;  // stdout and stderr
};

// Starts the executable with `args`, stdout and stderr into err_file; `env` ("NAME=value")
// is added to its environment.
inline pid_t spawn(const std::vector<std::string>& args, const std::filesystem::path& err_file,
                   const std::string& env = "") {
    const pid_t pid = ::fork();
    if (pid == 0) {
        std::vector<char*> argv;
        std::string exe = executable.string();
        argv.push_back(exe.data());
        std::vector<std::string> copy = args;
        for (auto& a : copy) argv.push_back(a.data());
        argv.push_back(nullptr);
        const int fd = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ::dup2(fd, 2);
        ::dup2(fd, 1);
        if (!env.empty()) ::putenv(const_cast<char*>(env.c_str()));
        ::execv(exe.c_str(), argv.data());
        ::_exit(127);
    }
    return pid;
}

inline int wait_for(pid_t pid) {
    int st = 0;
    ::waitpid(pid, &st, 0);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
}

inline std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

// Runs the executable to its end; what it printed goes to dir/stderr.txt and into err.
inline Run run(const std::vector<std::string>& args, const std::filesystem::path& dir, const std::string& env = "") {
    const std::filesystem::path err = dir / "stderr.txt";
    Run r;
    r.status = wait_for(spawn(args, err, env));
    r.err = slurp(err);
    return r;
}

// configs/tiny.json with changes, written as dir/name.
inline std::filesystem::path write_config(const std::filesystem::path& dir,
                                          const std::function<void(nlohmann::json&)>& change,
                                          const std::string& name = "config.json") {
    nlohmann::json j = nlohmann::json::parse(std::ifstream(source_dir / "configs" / "tiny.json"));
    change(j);
    const std::filesystem::path p = dir / name;
    std::ofstream(p) << j.dump(2);
    return p;
}

// configs/tiny.json made adaptive (sweep/plan/adaptive.hpp): 2 to 4 replicas, the weakening
// boundary refined within a factor 1.5 in u (at most 3 added frequencies), at the given
// pressures; a few seconds on one thread.
inline void make_adaptive(nlohmann::json& j, const std::vector<double>& pressures = {1}) {
    j["run"]["replicas"] = {{"min", 2}, {"max", 4}};
    j["run"]["reference_replicas"] = 2;
    j["grid"]["pressure"] = pressures;
    j["grid"]["frequency"] = {0.05, 0.5};
    j["grid"]["amplitude"] = {1};
    j["grid"]["refine"] = {{"boundaries", {"weakening", "superlubric"}}, {"ratio", 1.5}, {"max_points", 3}};
}

// Every dataset of /jobs (series included), /points and /phase_diagram, as text with full
// precision, except the timings (wall_time): two files with equal contents hold the same
// results bit for bit.
inline std::map<std::string, std::string> contents(const std::filesystem::path& file) {
    std::map<std::string, std::string> out;
    const h5::File f = h5::File::open_read(file);
    std::function<void(const h5::Location&, const std::string&)> walk = [&](const h5::Location& g,
                                                                           const std::string& prefix) {
        for (const std::string& name : g.members()) {
            if (name == "wall_time") continue;
            const std::string path = prefix + "/" + name;
            if (g.is_group(name)) {
                walk(g.open_group(name), path);
                continue;
            }
            const h5::Dataset d = g.open_dataset(name);
            std::ostringstream os;
            os.precision(17);
            try {
                for (double v : d.read<double>()) os << v << ";";
            } catch (const std::runtime_error&) {
                try {
                    for (const auto& s : d.read_strings()) os << s << ";";
                } catch (const std::runtime_error&) {
                    for (auto v : d.read_enum()) os << v << ";";
                }
            }
            out[path] = os.str();
        }
    };
    for (const char* group : {"jobs", "points", "phase_diagram", "boundaries"})
        if (f.is_group(group)) walk(f.open_group(group), std::string("/") + group);
    return out;
}

inline void check_same(const std::map<std::string, std::string>& a, const std::map<std::string, std::string>& b) {
    REQUIRE(a.size() == b.size());
    for (const auto& [k, v] : a) {
        CAPTURE(k);
        REQUIRE(b.count(k) == 1);
        CHECK(v == b.at(k));
    }
}

}  // namespace vibroshear::testing
