// The sweep's data model: a job (one state point), what running it measured,
// and the row a results file holds for it.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/scene.hpp"

namespace vibroshear {

// How a job's spheres start (run.start): "dense", at rest at the random placement, so that
// the load compresses them (the study's protocol); "dilated", the same placement with
// random velocities of the vibration's speed (each component normal, standard deviation
// 2 pi f A, or V at f = 0), a hot gas that the vibration may or may not sustain; "kicked",
// dense, with the vibration restarted from phase 0 at the production window's start, as
// LAMMPS's fix move redefined there moves the plane (Scene::vibration_restart): a jump of
// the plane's velocity from 2 pi f A cos(omega t_w) to 2 pi f A, set by the transient's
// phase omega t_w (none after whole periods).
enum class StartKind : int { dense = 0, dilated = 1, kicked = 2 };
inline const char* start_name(StartKind s) {
    return s == StartKind::dilated ? "dilated" : s == StartKind::kicked ? "kicked" : "dense";
}
// The start named `name`, if it is one.
inline std::optional<StartKind> start_of(std::string_view name) {
    for (StartKind s : {StartKind::dense, StartKind::dilated, StartKind::kicked})
        if (name == start_name(s)) return s;
    return std::nullopt;
}

// Run lengths, in d/V (docs/model.md §3).
struct RunParams {
    double transient = 100.0;        // discarded before the production window
    double production = 300.0;       // production window (rounded to whole vibration periods)
    double sample_interval = 0.05;   // each sample averages every step's value over this interval
    double checkpoint_interval = 20.0;  // simulated time between checkpoints of a running job
    int histogram_bins = 60;         // bins of the H/d histogram
    // Adaptive production (sweep/run/job_runner.hpp): with target_error > 0 the window is
    // extended, in whole vibration periods, until mu and H do not drift and the standard
    // error of mean(mu) is at most target_error * max(|mean mu|, 0.01), or the window
    // reaches max_production. 0: off (the window is run.production).
    double target_error = 0.0;       // relative standard error of mean(mu) to reach
    double max_production = 0.0;     // cap on the window, d/V (>= production; 4 x production by default)
    StartKind start = StartKind::dense;  // in a job's identity only when not dense (grid.cpp)
};

// One state point of the grid, fully resolved.
struct JobSpec {
    std::uint64_t id = 0;        // stable identity: hash of the resolved parameters (see grid.hpp)
    SceneParams scene;           // the whole scene, with pressure, frequency, amplitude and seed set
    RunParams run;
    bool reference = false;      // the f = 0 reference job of its pressure
    int replica = 0;             // which of the state point's independent runs (0 .. run.replicas - 1)
};

// How a job ended.
enum class JobStatus : int {
    ok = 0,        // finished, steady over the window
    drifting = 1,  // finished, but H or mu drifts over the window (see Analysis)
    failed = 2,    // stopped: non-finite values, overlap beyond bound, sphere through a plane
};

// One time series of samples; every vector has the same length. Its fields, with their
// units and meanings, are listed once in series_fields below: the job records, the
// checkpoints, the results file and the checks all go through that table.
struct TimeSeries {
    std::vector<double> t;          // end time of each sample interval, d/V, from the start of production
    std::vector<double> H;          // plane separation, d
    std::vector<double> mu;         // -Fx_top / (p Lx Ly)
    std::vector<double> Fz_top;     // z force of the grains on the shearing plane
    std::vector<double> Fz_bottom;  // z force of the grains on the vibrating plane
    std::vector<double> power;      // power the vibrating plane delivers to the grains, -Fz_b v_b
    std::vector<double> max_overlap;  // largest overlap / d seen in the interval
    std::size_t size() const { return t.size(); }
};

// One field of TimeSeries: its name (in job records and the results file), the member,
// its units (spelled as in results_schema/README.md) and its meaning.
struct SeriesField {
    const char* name;
    std::vector<double> TimeSeries::*member;
    const char* units;
    const char* description;
};

// Every field of TimeSeries, in this order (the checkpoint format and the job records'
// checksum depend on it: append, never reorder). t comes first: the others are over it.
inline constexpr std::array<SeriesField, 7> series_fields{{
    {"t", &TimeSeries::t, "d/V", "end time of each sample interval, from the start of production"},
    {"H", &TimeSeries::H, "d", "plane separation, averaged over the sample interval"},
    {"mu", &TimeSeries::mu, "1", "-Fx_top / (p Lx Ly), averaged over the sample interval"},
    {"Fz_top", &TimeSeries::Fz_top, "rho_p V^2 d^2", "z force of the grains on the shearing plane"},
    {"Fz_bottom", &TimeSeries::Fz_bottom, "rho_p V^2 d^2", "z force of the grains on the vibrating plane"},
    {"power", &TimeSeries::power, "rho_p V^3 d^2", "power the vibrating plane gives the grains, -Fz_b v_b"},
    {"max_overlap", &TimeSeries::max_overlap, "d", "largest overlap / d in the sample interval"},
}};

// The first field of `s` whose length differs from that of s.t (nullptr when they agree).
inline const SeriesField* unequal_series_field(const TimeSeries& s) {
    for (const SeriesField& f : series_fields)
        if ((s.*f.member).size() != s.t.size()) return &f;
    return nullptr;
}

// The energy account of a job's production window (output.energy; engine/system.hpp,
// EnergyAccount): the system is the spheres and the shearing plane's z motion.
struct JobEnergy {
    bool on = false;            // kept (output.energy); the other fields are 0 otherwise
    double work_bottom = 0.0;   // of the vibrating plane's contact forces on the spheres
    double work_load = 0.0;     // of the load p Lx Ly on the shearing plane
    double work_shear = 0.0;    // of what holds the shearing plane at V along x
    double work_gravity = 0.0;  // of gravity (0 without)
    double dissipated = 0.0;    // by the dashpots and tangential forces
    double kinetic_change = 0.0;  // of the spheres and the shearing plane, over the window
    double elastic_change = 0.0;  // of the contacts, over the window
    double input() const { return work_bottom + work_load + work_shear + work_gravity; }
    // (input - dissipated - kinetic_change - elastic_change) / max(|input|, dissipated)
    double balance_error() const {
        const double flow = std::max(std::abs(input()), dissipated);
        return flow > 0.0 ? (input() - dissipated - kinetic_change - elastic_change) / flow : 0.0;
    }
};

// What running one job produced, before any statistics. This is what the journal
// keeps: the results file is rebuilt from these records alone.
struct JobOutcome {
    JobSpec spec;
    bool failed = false;
    std::string failure;         // reason when failed (empty otherwise)
    double failure_time = 0.0;   // simulated time of the failure, d/V
    std::int64_t steps = 0;      // time steps run in all (transient + production)
    std::int64_t transient_steps = 0;
    double dt = 0.0;             // time step used
    double wall_time = 0.0;      // seconds of computing (summed over resumed pieces)
    double window = 0.0;         // production window actually run, d/V
    // Why production stopped: "window" (run.target_error off: the window of run.production),
    // "target met" (adaptive: no drift and the error target reached), "cap reached: <what
    // was still unmet>" (adaptive: the window reached run.max_production); empty for a
    // job that failed before its window ended.
    std::string production_stop;
    double max_overlap = 0.0;    // largest overlap / d over the whole run: transient, window, and a failure's own
    JobEnergy energy;            // over the production window (up to a failure), when asked
    TimeSeries series;           // production samples
};

}  // namespace vibroshear
