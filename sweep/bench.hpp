// `vibroshear bench`: the engine's speed on the default scene in its dense sheared
// steady state (SPEC section 11), on one thread.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "engine/scene.hpp"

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
};

// Runs the benchmark; returns the JSON object printed as the last line.
nlohmann::json run_bench(const BenchOptions& options);

}  // namespace vibroshear
