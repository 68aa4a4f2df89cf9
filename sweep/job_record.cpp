// A job record: one JobOutcome in a small HDF5 file. Scalars are root attributes
// ("scene.<field>", "run.<field>", then the outcome's own fields), the series are
// datasets of the group /series. Doubles are stored as IEEE binary64, so they read
// back bitwise equal.
#include "sweep/job_record.hpp"

#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

#include "sweep/h5.hpp"
#include "sweep/param_fields.hpp"

namespace vibroshear {

namespace {

constexpr std::int64_t record_version = 1;

// Attributes added to version 1 records after it was first written: a record without
// one (written by an older vibroshear) reads it as the struct's default, which is what
// that older version ran (replica 0, no adaptive production).
bool added_later(std::string_view name) {
    for (const std::string_view n : {"replica", "run.target_error", "run.max_production", "production_stop"})
        if (n == name) return true;
    return false;
}

// Every field of the records' structs, each once: writing and reading share these lists
// (the scene's and the run's from sweep/param_fields.hpp).
template <class Outcome, class F> void visit_outcome(Outcome& o, F&& f) {
    f("id", o.spec.id);
    f("reference", o.spec.reference);
    f("replica", o.spec.replica);
    visit_scene(o.spec.scene, f);
    visit_run(o.spec.run, f);
    f("failed", o.failed);
    f("failure", o.failure);
    f("failure_time", o.failure_time);
    f("steps", o.steps);
    f("transient_steps", o.transient_steps);
    f("dt", o.dt);
    f("wall_time", o.wall_time);
    f("window", o.window);
    f("production_stop", o.production_stop);
    f("max_overlap", o.max_overlap);
}

template <class Series, class F> void visit_series(Series& s, F&& f) {
    f("t", s.t);
    f("H", s.H);
    f("mu", s.mu);
    f("Fz_top", s.Fz_top);
    f("Fz_bottom", s.Fz_bottom);
    f("power", s.power);
    f("max_overlap", s.max_overlap);
}

}  // namespace

void write_job_record(const std::filesystem::path& path, const JobOutcome& outcome) {
    h5::File file = h5::File::create(path);
    file.write_attribute("program", "vibroshear");
    file.write_attribute("record", "job");
    file.write_attribute("record_version", record_version);
    visit_outcome(outcome, [&file](const char* name, const auto& value) {
        using V = std::decay_t<decltype(value)>;
        if constexpr (std::is_same_v<V, bool>) file.write_attribute(name, std::int64_t{value ? 1 : 0});
        else if constexpr (std::is_same_v<V, int>) file.write_attribute(name, std::int64_t{value});
        else if constexpr (std::is_same_v<V, std::string>) file.write_attribute(name, std::string_view(value));
        else file.write_attribute(name, value);  // double, int64, uint64
    });
    h5::Group series = file.create_group("series");
    visit_series(outcome.series, [&series](const char* name, const std::vector<double>& v) {
        series.write<double>(name, v);
    });
    file.flush();
}

JobOutcome read_job_record(const std::filesystem::path& path) {
    h5::File file = h5::File::open_read(path);
    const std::string where = path.string();
    if (!file.has_attribute("record") || file.string_attribute("record") != "job")
        throw std::runtime_error(where + " is not a vibroshear job record");
    if (file.attribute<std::int64_t>("record_version") != record_version)
        throw std::runtime_error(where + ": unsupported job record version");
    JobOutcome outcome;
    visit_outcome(outcome, [&file, &where](const char* name, auto& value) {
        using V = std::decay_t<decltype(value)>;
        if (added_later(name) && !file.has_attribute(name)) return;
        if constexpr (std::is_same_v<V, bool> || std::is_same_v<V, int>) {
            const std::int64_t v = file.attribute<std::int64_t>(name);
            if constexpr (std::is_same_v<V, bool>) {
                if (v != 0 && v != 1) throw std::runtime_error(where + ": attribute " + name + " is not 0 or 1");
                value = v == 1;
            } else {
                if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
                    throw std::runtime_error(where + ": attribute " + name + " is out of range");
                value = static_cast<int>(v);
            }
        } else if constexpr (std::is_same_v<V, std::string>) {
            value = file.string_attribute(name);
        } else {
            value = file.attribute<V>(name);
        }
    });
    h5::Group series = file.open_group("series");
    visit_series(outcome.series, [&series](const char* name, std::vector<double>& v) {
        v = series.open_dataset(name).read<double>();
    });
    const std::size_t n = outcome.series.t.size();
    visit_series(outcome.series, [&where, n](const char* name, const std::vector<double>& v) {
        if (v.size() != n) throw std::runtime_error(where + ": series " + name + " is not as long as series t");
    });
    // An older record of a finished job ran the window of run.production.
    if (!file.has_attribute("production_stop") && !outcome.failed) outcome.production_stop = "window";
    return outcome;
}

}  // namespace vibroshear
