// `vibroshear bench`: the engine's speed on the default scene in its dense sheared
// steady state (docs/performance.md), on one thread.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "engine/scene.hpp"
#include "engine/system.hpp"

namespace vibroshear {

struct BenchOptions {
    SceneParams scene;         // defaults: N = 3150, p = 1, f = 0
    double transient = 100.0;  // d/V run first to reach the dense sheared state (not timed; as the LAMMPS reference)
    double measure = 10.0;     // d/V timed
    int repeats = 3;           // timed pieces; the fastest is reported (the machine is shared)
    std::string state;         // if set: a checkpoint file of the dense state, read when it exists
                               // (the transient is skipped), written after the transient otherwise
    bool energy = false;       // keep the energy account over the timed steps (what it costs)
    int threads = 1;           // > 1: also N independent systems at once, one per thread (their speed per core)
    bool pair_statistics = false;  // also what the pair search works on (pair_statistics below)
};

// What the pair search works on, in a state (`start`, of `scene`): how the neighbours'
// gaps r - (R_i + R_j) are distributed (per flowing sphere, by bins up to 0.02 d), how many
// pairs are within one step's reach of a force (the gap dt max|v|; and within their own,
// dt (|v_i| + |v_j|) / 2, which the engine's reach pass uses), and how far spheres
// and listed pairs move over 1 step and over `build_steps` steps (the life of a contact
// list): the largest, 99th percentile and median displacement of a sphere, and of one
// sphere relative to the other of a pair within 0.02 d. A list that is rebuilt when
// spheres could have moved into reach can hold no fewer entries than these allow.
nlohmann::json pair_statistics(const Scene& scene, const SystemState& start, std::int64_t build_steps);

// Runs the benchmark; returns the JSON object printed as the last line.
nlohmann::json run_bench(const BenchOptions& options);

}  // namespace vibroshear
