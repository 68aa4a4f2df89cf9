#include "sweep/bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <vector>

#include <omp.h>

#include "engine/system.hpp"
#include "sweep/checkpoint.hpp"

namespace vibroshear {

nlohmann::json run_bench(const BenchOptions& options) {
    const Scene scene = make_scene(options.scene);
    System system(scene);
    const auto steps_of = [&](double t) { return std::max<std::int64_t>(1, std::llround(t / scene.dt)); };

    std::optional<JobCheckpoint> saved;
    if (!options.state.empty()) saved = read_checkpoint(options.state);
    if (saved) {
        if (saved->state.x.size() != static_cast<std::size_t>(scene.params.particles))
            throw std::runtime_error("bench: " + options.state + " holds another number of particles");
        system.restore(saved->state);
    } else {
        system.advance(steps_of(options.transient));
        if (!options.state.empty()) {
            JobCheckpoint c;
            c.state = system.save();
            write_checkpoint(options.state, c);
        }
    }
    const Health h = system.health();
    if (!h.ok(scene)) throw std::runtime_error("bench: the scene went wrong in the transient: " + h.problem(scene));

    const std::int64_t steps = steps_of(options.measure / std::max(1, options.repeats));
    double best = std::numeric_limits<double>::infinity(), total = 0.0;
    StepSums sums;
    if (options.energy) system.start_energy_account();
    const SystemState timed_start = system.save();  // the state every timing starts from
    const std::int64_t rebuilds_before = system.rebuilds(), contact_builds_before = system.contact_builds();
    for (int r = 0; r < std::max(1, options.repeats); ++r) {
        const auto start = std::chrono::steady_clock::now();
        system.advance(steps, sums);
        const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
        best = std::min(best, elapsed.count());
        total += elapsed.count();
    }
    const double per_step = best / static_cast<double>(steps);
    const double n = scene.params.particles;
    const double pairs = static_cast<double>(system.neighbours().pairs());
    nlohmann::json result = {
        {"ns_per_particle_step", per_step * 1e9 / n},
        {"ns_per_particle_step_mean", total / static_cast<double>(std::max(1, options.repeats) * steps) * 1e9 / n},
        {"ns_per_sphere_step", per_step * 1e9 / (n + 2.0 * scene.n_wall)},
        {"particles", scene.params.particles},
        {"wall_spheres", 2 * scene.n_wall},
        {"steps_timed", steps},
        {"repeats", options.repeats},
        {"dt", scene.dt},
        {"H", sums.H / static_cast<double>(sums.steps)},
        {"mu", -sums.Fx_top / static_cast<double>(sums.steps) / scene.load},
        {"listed_pairs_per_particle", pairs / n},
        {"contact_pairs_per_particle", static_cast<double>(system.contacts()) / n},
        {"wall_pairs_per_particle",
         static_cast<double>(system.bottom_pairs().particle.size() + system.top_pairs().particle.size()) / n},
        {"steps_per_rebuild",
         static_cast<double>(sums.steps) / static_cast<double>(std::max<std::int64_t>(1, system.rebuilds() - rebuilds_before))},
        {"steps_per_contact_build",
         static_cast<double>(sums.steps) /
             static_cast<double>(std::max<std::int64_t>(1, system.contact_builds() - contact_builds_before))},
        {"system_bytes", system.bytes()},
        {"verlet_skin", system.skin()},
        {"threads", 1},
        {"energy", options.energy},
        {"friction", scene.params.friction},
        {"contact_law", contact_law_name(scene.params.contact_law)},
        {"dispersity", scene.params.dispersity},
        {"gravity", scene.params.gravity},
    };
    if (options.energy) {
        const EnergyAccount e = system.energy_account();
        result["energy_balance_error"] = e.imbalance() / std::max(std::abs(e.input()), e.dissipated);
    }
    // N independent systems at once, one per thread (as a sweep runs them), each from the
    // same start and timed over the same steps: whether they slow each other (shared
    // caches, memory bandwidth). parallel_efficiency = the lone system's ns per
    // particle-step over the mean of theirs (1: no loss per core).
    if (options.threads > 1) {
        std::vector<double> ns(static_cast<std::size_t>(options.threads));
#pragma omp parallel num_threads(options.threads)
        {
            const int t = omp_get_thread_num();
            System own(scene);
            own.restore(timed_start);
            double own_best = std::numeric_limits<double>::infinity();
#pragma omp barrier
            for (int r = 0; r < std::max(1, options.repeats); ++r) {
                const auto start = std::chrono::steady_clock::now();
                own.advance(steps);
                const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
                own_best = std::min(own_best, elapsed.count());
            }
            ns[static_cast<std::size_t>(t)] = own_best / static_cast<double>(steps) * 1e9 / n;
        }
        double mean = 0.0;
        for (const double x : ns) mean += x / static_cast<double>(ns.size());
        result["threads"] = options.threads;
        result["ns_per_particle_step_parallel"] = mean;
        result["ns_per_particle_step_each"] = ns;
        result["parallel_efficiency"] = result["ns_per_particle_step"].get<double>() / mean;
    }
    return result;
}

}  // namespace vibroshear
