// A whole sweep: the grid's jobs run with OpenMP, one DEM system per thread, longest
// jobs first; finished jobs go to the journal and the results file (see journal.hpp).
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/io/provenance.hpp"
#include "sweep/plan/job_plan.hpp"
#include "sweep/run/progress.hpp"

namespace vibroshear {

struct JobCheckpoint;  // sweep/run/checkpoint.hpp
struct JobHooks;       // sweep/run/job_runner.hpp

struct SweepOptions {
    int threads = 0;  // 0: OpenMP's default (all cores)
    ProgressMode progress = ProgressMode::automatic;
    double progress_interval = 300.0;  // seconds between summary lines off a terminal (line mode)
    double rebuild_interval = 30.0;  // seconds between rebuilds of the results file while running
    // Hooks of sweep/cluster/distributed.cpp (empty in a plain sweep). select_jobs: the jobs this run
    // owns, from the grid's (a --shard's share). run_job: runs one job in place of run_job of
    // sweep/run/job_runner.hpp (the MPI farm sends it to a free slot on some rank).
    std::function<std::vector<JobSpec>(std::vector<JobSpec>)> select_jobs;
    std::function<std::optional<JobOutcome>(const JobSpec&, const std::optional<JobCheckpoint>&, const JobHooks&)>
        run_job;
    // What the results file records of the command (command_line, derived_from); the
    // sweep writes it with the threads it runs.
    Provenance provenance;
};

// Where a sweep's time went in this run of it: thread-seconds (wall x threads) against
// the seconds the workers spent in the engine, in checkpoints, and in the rest of their
// jobs; the remainder is outside the jobs. The writer thread's CPU time is apart: on a
// machine with no core to spare it is taken from the workers.
struct SweepTiming {
    int threads = 0;
    double wall = 0, in_jobs = 0, engine = 0, checkpoints = 0, writer_cpu = 0;
    std::string line() const;
};

struct SweepReport {
    int jobs = 0;             // in the grid
    int already_done = 0;     // found in the journal
    int finished = 0;         // on record and not failed (in the results file), over the whole sweep
    int ran = 0;              // finished in this run
    int failed = 0, drifting = 0;  // over the whole sweep
    int phase_compared = 0, phase_agree = 0;  // points whose measured phase is determined, against eqs. 2 and 3
    int phase_undetermined = 0;               // vibrated points whose interval straddles a phase boundary
    int bistable = 0;                         // points whose replicas fall on two branches
    int rounds = 0;                           // rounds of the adaptive plan (0: none, or not adaptive)
    std::vector<std::string> failures;  // "p=.. f=.. A=..: reason"
    bool interrupted = false;
    SweepTiming timing;  // this run's (the jobs it ran or continued)
    std::string summary_line() const;
};

// Runs (or resumes) the sweep into `out`. Throws on config or journal errors, and IoError
// (sweep/io/io_error.hpp) when the journal or the results file cannot be written: the sweep
// then stops cleanly (running jobs at their next checkpoint or at once, none recorded as
// failed, everything recorded kept) and resumes once the cause is fixed.
SweepReport run_sweep(const SweepConfig& config, const std::filesystem::path& out, const SweepOptions& options);

// The random initial placement of each job (engine/system.cpp: without overlap, at
// scene.initial_packing, from the job's own seed), run as the job would run it: the jobs
// whose placement fails, each with "p=.. f=.. A=..: <the engine's reason>". Deterministic
// (a job's seed is a function of its identity). Used by `vibroshear check`.
struct PlacementProblem {
    JobSpec job;
    std::string reason;
};
std::vector<PlacementProblem> check_placements(const std::vector<JobSpec>& jobs, int threads = 0);

// Sorts `order` (indices into `jobs`, `cost` their job_cost) into the order a sweep runs
// them: the f = 0 references first (every other point's mu/mu0, phase and eps need their
// pressure's mu0, so a sweep stopped early, or a stage of a long one, has them; they are
// the cheapest jobs, so the makespan barely moves), then longest first (cost grows as
// 1/dt ~ sqrt(p)), so that threads finish together; ties in grid order, so the schedule
// is reproducible. `vibroshear check` estimates the wall time of this same schedule.
void sort_in_schedule_order(std::vector<std::size_t>& order, const std::vector<JobSpec>& jobs,
                            const std::vector<double>& cost);

// Asks a running sweep to stop (async-signal-safe, from a signal handler); returns how
// many times it was asked. The first time its jobs stop at their next checkpoints; from
// the second on, running jobs are abandoned at once (each loses only its progress since its
// last checkpoint), finished ones are still recorded and the results file rebuilt.
int request_stop();

}  // namespace vibroshear
