// Faults a new user meets (docs/reliability.md) on the command line, each reproduced
// through the executable: Ctrl-C, command-line mistakes, help, each command's own
// errors, a grid value given twice, the resolved config, merge's I/O error.
#include <doctest/doctest.h>

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <regex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/run/journal.hpp"

#include "cli_helpers.hpp"
#include "fault_helpers.hpp"

namespace fs = std::filesystem;
using namespace vibroshear;
using nlohmann::json;
using namespace vibroshear::testing;
using namespace vibroshear::testing::fault_tests;

// ---- 10. Ctrl-C ----

TEST_CASE("fault 10: after Ctrl-C the last line counts the finished jobs - a second Ctrl-C stops at once") {
    const fs::path dir = scratch("interrupt");
    // Jobs of several seconds with no checkpoint before their end: one Ctrl-C would wait for it.
    const fs::path config = write_config(dir, [](json& j) {
        j["run"]["production"] = 800;
        j["run"]["checkpoint_interval"] = 2000;
    });
    const fs::path out = dir / "s.h5";
    const pid_t pid = spawn({"sweep", config.string(), "--out", out.string(), "--threads", "1"}, dir / "run.txt");
    // The handlers are in place once the journal exists (the config is parsed before it).
    for (int k = 0; k < 200 && !fs::exists(journal_folder(out) / "config.json"); ++k)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    ::kill(pid, SIGINT);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    const auto second = std::chrono::steady_clock::now();
    ::kill(pid, SIGINT);
    const int status = wait_for(pid);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - second).count();
    const std::string err = slurp(dir / "run.txt");
    CAPTURE(err);
    CHECK(status == 3);
    CHECK(seconds < 3.0);
    const std::size_t recorded = files_in(journal_folder(out) / "jobs").size();
    CHECK(recorded < 6);
    CHECK(err.find("vibroshear: " + std::to_string(recorded) + " of 6 jobs finished") != std::string::npos);
    CHECK(err.find("interrupted: run the same command again to resume") != std::string::npos);
    CHECK(err.find("failed") == std::string::npos);
}

// ---- 11. command-line mistakes ----

TEST_CASE("fault 11: command-line mistakes exit with 1 and CLI11's message - ranges are readable - help works") {
    const fs::path dir = scratch("cli");
    for (const std::vector<std::string>& args :
         std::vector<std::vector<std::string>>{{}, {"frobnicate"}, {"sweep"}, {"sweep", "no_such.json", "--out", "x.h5"},
                                               {"bench", "--transient", "-1"}, {"bench", "--particles", "0"},
                                               {"sweep", "--threads", "-2"}, {"check", "--bogus"}}) {
        const Run r = run(args, dir);
        CAPTURE(r.err);
        CHECK(r.status == 1);
        CHECK_FALSE(std::regex_search(r.err, std::regex("[0-9]{20}")));
    }
    CHECK(run({"bench", "--transient", "-1"}, dir).err.find("--transient: Value -1 must be > 0") != std::string::npos);
    CHECK(run({"frobnicate"}, dir).err.find("unknown command \"frobnicate\"") != std::string::npos);
    CHECK(run({}, dir).err.find("Subcommands:") != std::string::npos);
    const Run help = run({"help"}, dir);
    CHECK(help.status == 0);
    CHECK(help.err.find("Subcommands:") != std::string::npos);
    CHECK(help.err.find("sweep") != std::string::npos);
    // every command with its options and their defaults
    CHECK(help.err.find("status") != std::string::npos);
    CHECK(help.err.find("--progress TEXT:{auto,always,never}=auto") != std::string::npos);
    CHECK(help.err.find("--transient FLOAT:POSITIVE=100") != std::string::npos);
    const Run bench_help = run({"bench", "--help"}, dir);
    CHECK(bench_help.status == 0);
    CHECK_FALSE(std::regex_search(bench_help.err, std::regex("[0-9]{20}")));
}

// ---- 12. what a new user trips on ----

TEST_CASE("fault 12: help COMMAND prints that command's help - an unknown one is named with the commands") {
    const fs::path dir = scratch("help_command");
    const Run sweep_help = run({"help", "sweep"}, dir);
    CAPTURE(sweep_help.err);
    CHECK(sweep_help.status == 0);
    CHECK(sweep_help.err.find("Run a sweep, or resume it when FILE.h5 exists\nUsage: ") == 0);
    CHECK(sweep_help.err.find("vibroshear sweep [OPTIONS] config") != std::string::npos);
    CHECK(sweep_help.err.find("--progress-interval FLOAT:POSITIVE=300") != std::string::npos);
    CHECK(sweep_help.err.find("--verbose") != std::string::npos);
    CHECK(sweep_help.err.find("--transient") == std::string::npos);  // bench's, not sweep's
    CHECK(sweep_help.err.find("Exit status: 0 every job finished; 1 bad input") != std::string::npos);
    const Run bench_help = run({"help", "bench"}, dir);
    CHECK(bench_help.status == 0);
    CHECK(bench_help.err.find("--transient FLOAT:POSITIVE=100") != std::string::npos);
    const Run unknown = run({"help", "swep"}, dir);
    CHECK(unknown.status == 1);
    CHECK(unknown.err == "vibroshear: help: unknown command \"swep\" (did you mean \"sweep\"?) (commands: sweep, merge, "
                         "rewindow, export, check, bench, status, help)\n");
    const Run far = run({"help", "frobnicate"}, dir);
    CHECK(far.status == 1);
    CHECK(far.err == "vibroshear: help: unknown command \"frobnicate\" (commands: sweep, merge, rewindow, export, check, "
                     "bench, status, help)\n");
    // the whole help as before, and the exit statuses in it
    const Run all = run({"help"}, dir);
    CHECK(all.status == 0);
    CHECK(all.err.find("--transient FLOAT:POSITIVE=100") != std::string::npos);
    const Run top = run({"--help"}, dir);
    CHECK(top.status == 0);
    CHECK(top.err.find("Exit status: 0 done; 1 bad input (config, command line, a file that does not exist, an output "
                       "path that is a directory, in a folder that does not exist or cannot be written): nothing was run "
                       "or written; 2 sweep, merge: some jobs failed; 3 sweep: interrupted") != std::string::npos);
}

TEST_CASE("fault 12: every command-line mistake has the program's prefix - mistyped options and commands get a did-you-mean") {
    const fs::path dir = scratch("did_you_mean");
    const fs::path config = write_config(dir, [](json&) {});
    const std::string c = config.string(), out = (dir / "s.h5").string();
    const std::vector<std::pair<std::vector<std::string>, std::string>> said = {
        {{"sweep", "nope.json", "--out", out},
         "vibroshear: sweep: config: nope.json does not exist\nvibroshear: run 'vibroshear help sweep' for its options\n"},
        {{"sweep", dir.string(), "--out", out},
         "vibroshear: sweep: config: " + dir.string() +
             " is a directory, not a file\nvibroshear: run 'vibroshear help sweep' for its options\n"},
        {{"sweep", c, "--out", out, "--thread", "2"},
         "vibroshear: sweep: unknown option --thread (did you mean --threads?)\nvibroshear: run 'vibroshear help sweep' "
         "for its options\n"},
        {{"sweep", c, "--out", out, "--progres=never"},
         "vibroshear: sweep: unknown option --progres (did you mean --progress?)\nvibroshear: run 'vibroshear help "
         "sweep' for its options\n"},
        {{"check", c, "--threds", "1", "--show-confi"},
         "vibroshear: check: unknown option --threds (did you mean --threads?)\nvibroshear: check: unknown option "
         "--show-confi (did you mean --show-config?)\nvibroshear: run 'vibroshear help check' for its options\n"},
        {{"check", "--bogus"},
         "vibroshear: check: unknown option --bogus (options: --help, -h, --threads, --ns-per-particle-step, "
         "--show-config)\nvibroshear: run 'vibroshear help check' for its options\n"},
        {{"sweep"}, "vibroshear: sweep: config is required\nvibroshear: run 'vibroshear help sweep' for its options\n"},
        {{"swep", c}, "vibroshear: unknown command \"swep\" (did you mean \"sweep\"?) (commands: sweep, merge, rewindow, "
                      "export, check, bench, status, help)\nvibroshear: run 'vibroshear help' for more information\n"},
        {{"--bogus"}, "vibroshear: unknown option --bogus (options: --help, -h, --version)\nvibroshear: run 'vibroshear "
                      "help' for the commands\n"},
    };
    for (const auto& [args, text] : said) {
        CAPTURE(args);
        const Run r = run(args, dir);
        CHECK(r.status == 1);
        CHECK(r.err == text);
    }
    CHECK_FALSE(fs::exists(dir / "s.h5"));
    CHECK_FALSE(fs::exists(journal_folder(dir / "s.h5")));
}

TEST_CASE("fault 12: each command says what it could not do - export's errors, an --out that cannot be written is exit 1") {
    const fs::path dir = scratch("own_errors");
    const fs::path config = write_config(dir, [](json&) {});
    const fs::path out = dir / "s.h5";
    REQUIRE(run({"sweep", config.string(), "--out", out.string(), "--progress", "never"}, dir).status == 0);
    // export into a folder that does not exist: bad input, nothing written, no resume advice
    const fs::path nowhere = dir / "no" / "p.csv";
    const Run missing = run({"export", out.string(), "--csv", nowhere.string()}, dir);
    CHECK(missing.status == 1);
    CHECK(missing.err == "vibroshear: export: --csv " + nowhere.string() + ": its folder " + (dir / "no").string() +
                             " does not exist (create it first)\n");
    const Run folder = run({"export", out.string(), "--csv", dir.string()}, dir);
    CHECK(folder.status == 1);
    CHECK(folder.err == "vibroshear: export: --csv " + dir.string() + " is a directory: give a file's name\n");
    // a write that fails (test hook: a full disk): exit 4, export's own words
    const fs::path csv = dir / "p.csv";
    const Run full = run({"export", out.string(), "--csv", csv.string()}, dir, "VIBROSHEAR_TEST_IO_FAULT=p.csv");
    CHECK(full.status == 4);
    CHECK(full.err == "vibroshear: export: cannot write the table: cannot write " + csv.string() +
                          ".tmp: No space left on device\nvibroshear: export: the results file is untouched: fix the "
                          "cause and run the same command again\n");
    CHECK_FALSE(fs::exists(csv));
    CHECK_FALSE(fs::exists(csv.string() + ".tmp"));
    const Run not_results = run({"export", config.string(), "--csv", csv.string()}, dir);
    CHECK(not_results.status == 1);
    CHECK(not_results.err.rfind("vibroshear: export: ", 0) == 0);
    for (const Run& r : {missing, folder, full, not_results}) CHECK(r.err.find("resume") == std::string::npos);
    // an --out whose folder cannot be written (procfs refuses every new file, even root's): exit 1, nothing run
    const Run proc = run({"sweep", config.string(), "--out", "/proc/x.h5"}, dir);
    CHECK(proc.status == 1);
    CHECK(proc.err.rfind("vibroshear: --out /proc/x.h5: cannot create files in its folder /proc: ", 0) == 0);
    CHECK(proc.err.find("resume") == std::string::npos);
    CHECK(proc.err.find("jobs") == std::string::npos);  // refused before the first line: nothing ran
    const Run proc_csv = run({"export", out.string(), "--csv", "/proc/p.csv"}, dir);
    CHECK(proc_csv.status == 1);
    CHECK(proc_csv.err.rfind("vibroshear: export: --csv /proc/p.csv: cannot create files in its folder /proc: ", 0) == 0);
}

TEST_CASE("fault 12: a grid value given twice is named in a warning by check and sweep - the sweep still runs") {
    const fs::path dir = scratch("duplicate_values");
    const fs::path config = write_config(dir, [](json& j) {
        j["grid"]["frequency"] = {0.5, 0.5};
        j["grid"]["pressure"] = {1, 4, 1, 1};
    });
    const std::string warnings = "vibroshear: warning: grid.pressure: 1 is given 3 times; its jobs run once\n"
                                 "vibroshear: warning: grid.frequency: 0.5 is given 2 times; its jobs run once\n";
    const Run check = run({"check", config.string()}, dir);
    CAPTURE(check.err);
    CHECK(check.status == 0);
    CHECK(check.err.rfind(warnings, 0) == 0);
    CHECK(check.err.find("valid, 6 jobs") != std::string::npos);
    const Run sweep = run({"sweep", config.string(), "--out", (dir / "s.h5").string(), "--progress", "never"}, dir);
    CAPTURE(sweep.err);
    CHECK(sweep.status == 0);
    CHECK(sweep.err.rfind(warnings, 0) == 0);
    CHECK(sweep.err.find("vibroshear: 6 of 6 jobs finished") != std::string::npos);
    // tiny.json itself: no such warning
    const Run plain = run({"check", write_config(dir, [](json&) {}, "plain.json").string()}, dir);
    CHECK(plain.err.find("is given") == std::string::npos);
}

TEST_CASE("fault 12: check --show-config prints the resolved config, every default filled in") {
    const fs::path dir = scratch("show_config");
    const fs::path config = write_config(dir, [](json&) {});
    const Run r = run({"check", config.string(), "--show-config"}, dir);
    CAPTURE(r.err);
    REQUIRE(r.status == 0);
    const std::string header = "resolved config (every default filled in: what the sweep runs):\n";
    const std::size_t at = r.err.find(header);
    REQUIRE(at != std::string::npos);
    const json shown = json::parse(r.err.substr(at + header.size()));
    CHECK(shown == load_config(config).resolved);
    CHECK(shown["scene"].contains("restitution"));  // a default tiny.json does not give
    CHECK(shown["scene"]["particles"] == 150);
    CHECK(r.err.find("\n  \"scene\": {\n") != std::string::npos);  // pretty-printed
    CHECK(run({"check", config.string()}, dir).err.find("resolved config") == std::string::npos);
}

TEST_CASE("fault 12: merge's I/O error says what merge could not do - the same merge then finishes it") {
    const fs::path dir = scratch("merge_io");
    const fs::path config = write_config(dir, [](json&) {});
    for (const char* shard : {"1/2", "2/2"}) {
        const std::string name = std::string("s") + shard[0] + ".h5";
        REQUIRE(run({"sweep", config.string(), "--out", (dir / name).string(), "--shard", shard, "--progress", "never"}, dir)
                    .status == 0);
    }
    const fs::path out = dir / "m.h5";
    const std::vector<std::string> merge = {"merge", out.string(), (dir / "s1.h5").string(), (dir / "s2.h5").string()};
    const Run full = run(merge, dir, "VIBROSHEAR_TEST_IO_FAULT=m.h5.tmp");
    CHECK(full.status == 4);
    CHECK(full.err == "vibroshear: merge: I/O error: cannot write " + out.string() +
                          ".tmp: No space left on device\nvibroshear: merge: " + out.string() +
                          " is not complete; the shards are untouched: fix the cause and run the same command again\n");
    const Run again = run(merge, dir);
    CAPTURE(again.err);
    CHECK(again.status == 0);
    CHECK(again.err.find("vibroshear merge: 6 of 6 jobs finished") != std::string::npos);
}
