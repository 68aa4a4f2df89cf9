// vibroshear: the command line. The only place where exceptions become exit codes
// (exit_statuses below, also in --help):
//   0  everything asked for was done
//   1  bad input (config, arguments, files; an output path that is a directory, in a
//      folder that does not exist or cannot be written): nothing was run or written
//   2  sweep, merge: some jobs failed (see the last line and the results file)
//   3  sweep: interrupted (signal), the same command resumes; merge: some jobs missing
//   4  I/O error while writing (disk full, the journal not writable): the sweep stopped
//      cleanly, no job recorded as failed, the same command resumes once it is fixed;
//      other commands: their output was not written, their inputs are untouched
//
// main parses the command line into one subcommand (sweep/cli/commands.hpp: the
// subcommands by group, each with its options) and runs it.
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "sweep/cli/cli_support.hpp"
#include "sweep/cli/commands.hpp"
#include "sweep/io/io_error.hpp"
#include "sweep/io/provenance.hpp"

#include "vibroshear_version.hpp"  // generated: VIBROSHEAR_VERSION, VIBROSHEAR_GIT_COMMIT

namespace {

const char* const exit_statuses =
    "Exit status: 0 done; 1 bad input (config, command line, a file that does not exist, an output path that is a "
    "directory, in a folder that does not exist or cannot be written): nothing was run or written; 2 sweep, merge: "
    "some jobs failed; 3 sweep: interrupted (the same command resumes), merge: some jobs missing; 4 I/O error while "
    "writing (disk full, the journal not writable): the sweep stops cleanly and the same command resumes once it is "
    "fixed; other commands write nothing and leave their inputs as they are.";

}  // namespace

int main(int argc, char** argv) {
    using namespace vibroshear;
    // What every results file this command writes records of it (the sweep adds its threads).
    Provenance provenance;
    for (int i = 0; i < argc; ++i) provenance.command_line += (i ? " " : "") + std::string(argv[i]);
    CLI::App app{"vibroshear: parameter sweeps of DEM simulations of vibrated granular shear flows"};
    app.require_subcommand(1);
    // Every option's help shows its default ("[auto]", "[0]"); subcommands inherit this.
    app.option_defaults()->always_capture_default();
    app.set_version_flag("--version", std::string(VIBROSHEAR_VERSION) + " (" + VIBROSHEAR_GIT_COMMIT + ")");
    app.footer(exit_statuses);

    cli::SweepArgs sweep_args;
    auto* sweep = cli::add_sweep_command(app, sweep_args);
    cli::MergeArgs merge_args;
    auto* merge = cli::add_merge_command(app, merge_args);
    cli::RewindowArgs rewindow_args;
    auto* rewindow = cli::add_rewindow_command(app, rewindow_args);
    cli::ExportArgs export_args;
    auto* exp = cli::add_export_command(app, export_args);
    cli::CheckArgs check_args;
    auto* check = cli::add_check_command(app, check_args);
    cli::BenchArgs bench_args;
    auto* bench = cli::add_bench_command(app, bench_args);
    cli::StatusArgs status_args;
    auto* status = cli::add_status_command(app, status_args);

    auto* help = app.add_subcommand("help", "Print this help, or a command's (help COMMAND)");
    std::string help_topic;
    help->add_option("command", help_topic, "The command whose options to print");
    for (CLI::App* sub : {exp, rewindow, check, bench, status, help})
        sub->footer("Exit status: 0 done; 1 bad input (nothing written); 4 I/O error while writing (nothing "
                    "written, the inputs untouched).");

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // Exit 1 for every command-line mistake (README: "1 bad input").
        return cli::command_line_error(app, e, argc, argv);
    }
    // What an I/O error stopped (exit 4), by command: only a sweep resumes.
    const auto io_failure = [&](const vibroshear::IoError& e) {
        const std::string what = e.what();
        if (*sweep)
            std::cerr << "vibroshear: I/O error: " << what
                      << "\nvibroshear: the sweep stopped; no job was recorded as a failure and every finished job "
                         "recorded is kept: fix the cause and run the same command again to resume\n";
        else if (*merge)
            std::cerr << "vibroshear: merge: I/O error: " << what << "\nvibroshear: merge: " << merge_args.out
                      << " is not complete; the shards are untouched: fix the cause and run the same command again\n";
        else if (*rewindow)
            std::cerr << "vibroshear: rewindow: I/O error: " << what << "\nvibroshear: rewindow: " << rewindow_args.out
                      << " was not written; the source is untouched\n";
        else if (*exp)
            std::cerr << "vibroshear: export: cannot write the table: " << what
                      << "\nvibroshear: export: the results file is untouched: fix the cause and run the same command "
                         "again\n";
        else
            std::cerr << "vibroshear: " << (app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name() + ": ")
                      << "I/O error: " << what << "\n";
        return 4;
    };
    try {
        if (*help) {
            if (help_topic.empty()) {  // the whole program's help, every command's options with their defaults
                std::cout << app.get_formatter()->make_help(&app, argv[0], CLI::AppFormatMode::All);
                return 0;
            }
            for (CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
                if (sub->get_name() == help_topic) {
                    std::cout << sub->help(argv[0]);
                    return 0;
                }
            const std::vector<std::string> commands = cli::command_names(app);
            const std::string near = cli::nearest(help_topic, commands);
            std::cerr << "vibroshear: help: unknown command \"" << help_topic << "\""
                      << (near.empty() ? "" : " (did you mean \"" + near + "\"?)") << " (commands: " << cli::joined(commands)
                      << ")\n";
            return 1;
        }
        if (*sweep) return cli::sweep_command(sweep_args, provenance);
        if (*merge) return cli::merge_command(merge_args, provenance);
        if (*rewindow) return cli::rewindow_command(rewindow_args, provenance);
        if (*exp) return cli::export_command(export_args);
        if (*check) return cli::check_command(check_args);
        if (*status) return cli::status_command(status_args);
        if (*bench) return cli::bench_command(bench_args);
    } catch (const vibroshear::IoError& e) {
        return io_failure(e);
    } catch (const std::exception& e) {
        // sweep's and check's messages name the config file; the others' their command.
        const std::string what = e.what();
        std::string command = app.get_subcommands().empty() ? "" : app.get_subcommands().front()->get_name();
        if (command == "sweep" || command == "check" || what.rfind(command + ":", 0) == 0) command.clear();
        std::cerr << "vibroshear: " << (command.empty() ? "" : command + ": ") << what << "\n";
        return 1;
    }
    return 1;
}
