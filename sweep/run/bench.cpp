// `vibroshear bench`: the engine timed on the default scene (see bench.hpp).
#include "sweep/run/bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <vector>

#include <omp.h>

#include "engine/system.hpp"
#include "sweep/run/checkpoint.hpp"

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
    if (options.pair_statistics)
        result["pair_statistics"] =
            pair_statistics(scene, timed_start, std::max<std::int64_t>(1, std::llround(result["steps_per_contact_build"].get<double>())));
    return result;
}

namespace {

// The largest, 99th-percentile and median of `v` (reordered).
nlohmann::json spread_of(std::vector<double>& v) {
    if (v.empty()) return {{"max", nullptr}, {"p99", nullptr}, {"median", nullptr}};
    auto at = [&v](double q) {
        const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
        std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
        return v[k];
    };
    return {{"max", *std::max_element(v.begin(), v.end())}, {"p99", at(0.99)}, {"median", at(0.5)}};
}

}  // namespace

nlohmann::json pair_statistics(const Scene& scene, const SystemState& start, std::int64_t build_steps) {
    constexpr double widest = 0.02;  // d: the gaps counted (the contact list's margin is 0.015 d)
    const std::vector<double> edges = {0.0, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, widest};
    const double Lx = scene.Lx, Ly = scene.Ly;
    const auto nearest = [](double d, double L) { return d - L * std::round(d / L); };
    System system(scene);
    system.restore(start);
    system.rebuild_neighbours();  // every pair within d + skin now is listed
    const int n = system.size();
    // The pairs of a Verlet list built now (every pair within d + skin, so every pair
    // within `widest`) with their gaps.
    struct Pair {
        int i, j;
    };
    auto near_pairs = [&](const System& s) {
        std::vector<Pair> pairs;
        std::vector<double> gaps;
        const NeighbourList& list = s.neighbours();
        const auto x = s.x(), y = s.y(), z = s.z();
        const auto diameters = s.diameters();
        for (int i = 0; i < list.rows(); ++i)
            for (int k = list.first()[i]; k < list.first()[i + 1]; ++k) {
                const int j = list.partner()[static_cast<std::size_t>(k)];
                const double dx = nearest(x[i] - x[j], Lx), dy = nearest(y[i] - y[j], Ly), dz = z[i] - z[j];
                const double contact = diameters.empty() ? 1.0 : 0.5 * (diameters[i] + diameters[j]);
                const double gap = std::sqrt(dx * dx + dy * dy + dz * dz) - contact;
                if (gap < widest) {
                    pairs.push_back({i, j});
                    gaps.push_back(gap);
                }
            }
        return std::pair{pairs, gaps};
    };
    const auto [pairs, gaps] = near_pairs(system);
    std::vector<double> speed(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i)
        speed[static_cast<std::size_t>(i)] =
            std::sqrt(system.vx()[i] * system.vx()[i] + system.vy()[i] * system.vy()[i] + system.vz()[i] * system.vz()[i]);
    const double reach = scene.dt * *std::max_element(speed.begin(), speed.end());  // |v_n| dt / 2 <= dt max|v| (contact_law.hpp)
    // Counted, then per flowing sphere: overlapping, then [edges[b - 1], edges[b]).
    std::vector<std::int64_t> count(edges.size(), 0);
    std::int64_t in_reach = 0, in_own_reach = 0;
    for (std::size_t k = 0; k < gaps.size(); ++k) {
        const double g = gaps[k];
        ++count[static_cast<std::size_t>(std::upper_bound(edges.begin(), edges.end(), g) - edges.begin())];
        in_reach += g < reach ? 1 : 0;
        // Within the pair's own reach, dt (|v_i| + |v_j|) / 2 (the engine's reach pads).
        const double own = 0.5 * scene.dt * (speed[static_cast<std::size_t>(pairs[k].i)] + speed[static_cast<std::size_t>(pairs[k].j)]);
        in_own_reach += g < own ? 1 : 0;
    }
    std::vector<double> per_bin;
    for (const std::int64_t c : count) per_bin.push_back(static_cast<double>(c) / n);
    nlohmann::json moves = nlohmann::json::array();
    for (const std::int64_t steps : {std::int64_t{1}, build_steps}) {
        // Spheres keep their index while no Verlet build re-sorts them: a stretch with a
        // build in it is run again from where it ended (a few tries).
        System s(scene);
        s.restore(start);
        bool measured = false;
        for (int attempt = 0; attempt < 8 && !measured; ++attempt) {
            s.rebuild_neighbours();  // (every near pair listed, and a stretch long before the next build)
            const std::vector<Pair> ps = near_pairs(s).first;
            const std::vector<double> x0(s.x().begin(), s.x().end()), y0(s.y().begin(), s.y().end()), z0(s.z().begin(), s.z().end());
            const std::int64_t builds = s.rebuilds();
            s.advance(steps);
            if (s.rebuilds() != builds) continue;
            std::vector<double> dx(static_cast<std::size_t>(n)), dy(dx.size()), dz(dx.size()), sphere(dx.size()), pair;
            for (std::size_t i = 0; i < dx.size(); ++i) {
                dx[i] = nearest(s.x()[i] - x0[i], Lx);
                dy[i] = nearest(s.y()[i] - y0[i], Ly);
                dz[i] = s.z()[i] - z0[i];
                sphere[i] = std::sqrt(dx[i] * dx[i] + dy[i] * dy[i] + dz[i] * dz[i]);
            }
            for (const Pair& q : ps) {
                const auto i = static_cast<std::size_t>(q.i), j = static_cast<std::size_t>(q.j);
                const double ex = dx[i] - dx[j], ey = dy[i] - dy[j], ez = dz[i] - dz[j];
                pair.push_back(std::sqrt(ex * ex + ey * ey + ez * ez));
            }
            moves.push_back({{"steps", steps}, {"sphere", spread_of(sphere)}, {"pair", spread_of(pair)}});
            measured = true;
        }
        if (!measured) moves.push_back({{"steps", steps}, {"sphere", nullptr}, {"pair", nullptr}, {"note", "a Verlet build in every try"}});
    }
    return {
        {"gap_edges", edges},
        {"pairs_per_particle", per_bin},  // [0]: overlapping; [b]: gaps in [gap_edges[b - 1], gap_edges[b])
        {"within_reach_per_particle", static_cast<double>(in_reach) / n},
        {"within_own_reach_per_particle", static_cast<double>(in_own_reach) / n},
        {"reach_gap", reach},
        {"displacement", moves},
    };
}

}  // namespace vibroshear
