// Grid expansion into jobs, their identities and their seeds.
#include "sweep/plan/grid.hpp"

#include "engine/random.hpp"
#include "sweep/config/param_fields.hpp"
#include "sweep/stats/analysis.hpp"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <unordered_set>

namespace vibroshear {
namespace {

// One "key=value\n" line; doubles as "%.17g" (round-trip exact), independent of the C locale.
// -0.0 is written as 0: the two are the same parameter (friction -0.0 runs as 0.0), so
// they must give one identity. Every other value's text is as before.
void put(std::string& text, const char* key, double x) {
    if (x == 0.0) x = 0.0;
    char buf[40];
    const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 17);
    text += key;
    text += '=';
    text.append(buf, r.ptr);
    text += '\n';
}

void put(std::string& text, const char* key, long long n) {
    text += key;
    text += '=';
    text += std::to_string(n);
    text += '\n';
}

void put(std::string& text, const char* key, std::uint64_t n) {
    text += key;
    text += '=';
    text += std::to_string(n);
    text += '\n';
}

}  // namespace

std::uint64_t fnv1a64(std::string_view text) {
    std::uint64_t h = 14695981039346656037ull;
    for (const char c : text) {
        h ^= static_cast<unsigned char>(c);
        h *= 1099511628211ull;
    }
    return h;
}

// Fixed key order (sweep/config/param_fields.hpp): every SceneParams field except seed (which
// is derived from the identity; scene.auto_stiffness and scene.max_overlap only when
// auto_stiffness is on, scene.overlap_model (as its number: calibrated 1, calibrated_flow 2) and
// scene.overlap_margin only with auto_stiffness and a calibrated model, scene.tangential_stiffness only with friction, scene.contact_law only
// when not linear, as its number: hertz 1, scene.dispersity only when > 0), every RunParams field (run.target_error and
// run.max_production only when target_error > 0: off, they leave the text as it was
// before they existed; run.start only when not dense, as its number: dilated 1), and the sweep seed. Changing
// this text changes every job's identity, so a results file made by another version is
// not resumed.
std::string job_canonical_text(const SceneParams& s, const RunParams& r, std::uint64_t sweep_seed, int replica) {
    std::string t = "vibroshear job v1\n";
    auto line = [&t](const char* key, const auto& value) {
        if constexpr (std::is_floating_point_v<std::decay_t<decltype(value)>>) put(t, key, static_cast<double>(value));
        else put(t, key, static_cast<long long>(value));
    };
    visit_scene(s, [&line, &s](const char* key, const auto& value) {
        const std::string_view k(key);
        if (k == "scene.seed") return;
        if (!s.auto_stiffness && (k == "scene.auto_stiffness" || k == "scene.max_overlap")) return;
        if (!(s.auto_stiffness && is_calibrated(s.overlap_model)) &&
            (k == "scene.overlap_model" || k == "scene.overlap_margin"))
            return;
        if (!(s.friction > 0) && k == "scene.tangential_stiffness") return;
        if (s.contact_law == ContactLaw::linear && k == "scene.contact_law") return;
        if (!(s.dispersity > 0) && k == "scene.dispersity") return;
        line(key, value);
    });
    visit_run(r, [&line, &r](const char* key, const auto& value) {
        const std::string_view k(key);
        if (k == "run.start") {
            if (r.start != StartKind::dense) line(key, value);
            return;
        }
        if (r.target_error > 0 || (k != "run.target_error" && k != "run.max_production")) line(key, value);
    });
    put(t, "sweep.seed", sweep_seed);
    if (replica != 0) put(t, "replica", static_cast<long long>(replica));
    return t;
}

std::uint64_t job_identity(const SceneParams& scene, const RunParams& run, std::uint64_t sweep_seed, int replica) {
    return fnv1a64(job_canonical_text(scene, run, sweep_seed, replica));
}

std::uint64_t job_seed(std::uint64_t sweep_seed, std::uint64_t job_id) {
    return mix64(sweep_seed ^ mix64(job_id));
}

std::string id_hex(std::uint64_t id) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(id));
    return buf;
}

std::vector<JobSpec> expand_grid(const SweepConfig& config) {
    std::vector<JobSpec> jobs;
    const std::vector<Settings> combinations = setting_combinations(config);
    std::vector<std::size_t> combination_of;  // per job, for the order
    for (std::size_t c = 0; c < combinations.size(); ++c) {
        SceneParams scene = config.scene;
        RunParams run = config.run;
        apply_settings(combinations[c], scene, run);
        auto add = [&](double p, double f, double a, bool reference) {
            for (int replica = 0; replica < config.replicas_of(reference); ++replica) {
                JobSpec j;
                j.scene = scene;
                j.scene.pressure = p;
                j.scene.frequency = f;
                j.scene.amplitude = a;
                j.run = run;
                j.reference = reference;
                j.replica = replica;
                j.id = job_identity(j.scene, j.run, config.seed, replica);
                j.scene.seed = job_seed(config.seed, j.id);
                jobs.push_back(j);
                combination_of.push_back(c);
            }
        };
        for (const double p : config.pressure.values) {
            add(p, 0.0, 0.0, true);
            for (const double f : config.frequency.values)
                if (f != 0.0)
                    for (const double a : config.amplitude.values)
                        if (!(vibration_intensity(p, f, a) < config.gamma_min) &&
                            !(config.u_max > 0 && velocity_amplitude(f, a) > config.u_max))
                            add(p, f, a, false);
        }
    }
    std::vector<std::size_t> order(jobs.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    auto key = [&](std::size_t i) {
        const JobSpec& x = jobs[i];
        return std::make_tuple(combination_of[i], x.scene.pressure, !x.reference, x.scene.frequency, x.scene.amplitude,
                               x.replica);
    };
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
    std::vector<JobSpec> sorted;
    sorted.reserve(jobs.size());
    std::unordered_set<std::uint64_t> seen;
    for (const std::size_t i : order)
        if (seen.insert(jobs[i].id).second) sorted.push_back(jobs[i]);
    return sorted;
}

}  // namespace vibroshear
