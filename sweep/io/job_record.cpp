// A job record: one JobOutcome in a small HDF5 file. Scalars are root attributes
// ("scene.<field>", "run.<field>", then the outcome's own fields), the series are
// datasets of the group /series. Doubles are stored as IEEE binary64, so they read
// back bitwise equal.
#include "sweep/io/job_record.hpp"

#include <bit>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>

#include "sweep/config/param_fields.hpp"
#include "sweep/io/h5.hpp"
#include "sweep/io/io_error.hpp"

namespace vibroshear {

namespace {

constexpr std::int64_t record_version = 1;

// Attributes added to version 1 records after it was first written: a record without
// one (written by an older vibroshear) reads it as the struct's default, which is what
// that older version ran (replica 0, no adaptive production).
bool added_later(std::string_view name) {
    for (const std::string_view n : {"replica", "run.target_error", "run.max_production", "production_stop",
                                      "scene.auto_stiffness", "scene.max_overlap", "scene.tangential_stiffness",
                                      "scene.contact_law", "scene.dispersity", "run.start",
                                      "scene.overlap_model", "scene.overlap_margin"})
        if (n == name) return true;
    return false;
}

// Every field of the records' structs, each once: writing and reading share these lists
// (the scene's and the run's from sweep/config/param_fields.hpp).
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

// The energy account (output.energy): in a record only when it was kept, so that the
// record and checksum of a job without it do not depend on these fields.
template <class Energy, class F> void visit_energy(Energy& e, F&& f) {
    f("energy.work_bottom", e.work_bottom);
    f("energy.work_load", e.work_load);
    f("energy.work_shear", e.work_shear);
    f("energy.work_gravity", e.work_gravity);
    f("energy.dissipated", e.dissipated);
    f("energy.kinetic_change", e.kinetic_change);
    f("energy.elastic_change", e.elastic_change);
}

// The series: the fields of sweep/config/job.hpp's series_fields, in their order.
template <class Series, class F> void visit_series(Series& s, F&& f) {
    for (const SeriesField& field : series_fields) f(field.name, s.*field.member);
}

// The record's checksum: 64-bit FNV-1a over the canonical bytes of every attribute of
// visit_outcome and every series of visit_series, in their order: for each, its name and
// a NUL, then the value as little-endian bytes (bool and int as int64, doubles as their
// IEEE bits, strings as their length then their bytes; a series as its length then its
// doubles). Stored as the uint64 attribute "checksum"; checked on read.
class Checksum {
public:
    void bytes(const void* data, std::size_t n) {
        const auto* p = static_cast<const unsigned char*>(data);
        for (std::size_t i = 0; i < n; ++i) {
            h_ ^= p[i];
            h_ *= 0x100000001b3ULL;
        }
    }
    void u64(std::uint64_t v) {
        unsigned char b[8];
        for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
        bytes(b, 8);
    }
    void name(const char* n) { bytes(n, std::char_traits<char>::length(n) + 1); }
    template <class V> void field(const char* n, const V& value) {
        // The optional scene fields are left out at their defaults (the linear law, no
        // dispersity, k_t/k_n = 2/7), so that the checksum of a record of a job that does
        // not use them does not depend on them.
        if constexpr (std::is_same_v<V, ContactLaw>) {
            if (value == ContactLaw::linear) return;
            name(n);
            u64(static_cast<std::uint64_t>(value));
            return;
        }
        if constexpr (std::is_same_v<V, OverlapModel>) {
            if (value == OverlapModel::impact) return;
            name(n);
            u64(static_cast<std::uint64_t>(value));
            return;
        }
        if constexpr (std::is_same_v<V, StartKind>) {
            if (value == StartKind::dense) return;
            name(n);
            u64(static_cast<std::uint64_t>(value));
            return;
        }
        if constexpr (std::is_same_v<V, double>) {
            if (std::string_view(n) == "scene.dispersity" && value == 0.0) return;
            if (std::string_view(n) == "scene.overlap_margin" && value == 1.0) return;
            if (std::string_view(n) == "scene.tangential_stiffness" && value == SceneParams{}.tangential_stiffness) return;
        }
        name(n);
        if constexpr (std::is_same_v<V, bool>) u64(value ? 1 : 0);
        else if constexpr (std::is_same_v<V, std::string>) u64(value.size()), bytes(value.data(), value.size());
        else if constexpr (std::is_same_v<V, double>) u64(std::bit_cast<std::uint64_t>(value));
        else u64(static_cast<std::uint64_t>(value));  // int, int64, uint64
    }
    void series(const char* n, const std::vector<double>& v) {
        name(n);
        u64(v.size());
        for (const double x : v) u64(std::bit_cast<std::uint64_t>(x));
    }
    std::uint64_t value() const { return h_; }

private:
    std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

template <class Outcome> std::uint64_t checksum_of(Outcome& o) {
    Checksum c;
    visit_outcome(o, [&c](const char* name, const auto& value) { c.field(name, value); });
    if (o.energy.on) visit_energy(o.energy, [&c](const char* name, const auto& value) { c.field(name, value); });
    visit_series(o.series, [&c](const char* name, const std::vector<double>& v) { c.series(name, v); });
    return c.value();
}

}  // namespace

std::uint64_t job_record_checksum(const JobOutcome& outcome) { return checksum_of(outcome); }

void write_job_record(const std::filesystem::path& path, const JobOutcome& outcome) {
    // Built in memory, then written out in one piece (sweep/run/checkpoint.hpp): `path` holds
    // the whole record or nothing, and a write error names the path and the OS error.
    h5::File file = h5::File::create_in_memory(path.string());
    file.write_attribute("program", "vibroshear");
    file.write_attribute("record", "job");
    file.write_attribute("record_version", record_version);
    visit_outcome(outcome, [&file](const char* name, const auto& value) {
        using V = std::decay_t<decltype(value)>;
        if constexpr (std::is_same_v<V, bool>) file.write_attribute(name, std::int64_t{value ? 1 : 0});
        else if constexpr (std::is_same_v<V, int>) file.write_attribute(name, std::int64_t{value});
        else if constexpr (std::is_same_v<V, ContactLaw>) file.write_attribute(name, std::string_view(contact_law_name(value)));
        else if constexpr (std::is_same_v<V, StartKind>) file.write_attribute(name, std::string_view(start_name(value)));
        else if constexpr (std::is_same_v<V, OverlapModel>)
            file.write_attribute(name, std::string_view(overlap_model_name(value)));
        else if constexpr (std::is_same_v<V, std::string>) file.write_attribute(name, std::string_view(value));
        else file.write_attribute(name, value);  // double, int64, uint64
    });
    if (outcome.energy.on)
        visit_energy(outcome.energy, [&file](const char* name, double value) { file.write_attribute(name, value); });
    h5::Group series = file.create_group("series");
    visit_series(outcome.series, [&series](const char* name, const std::vector<double>& v) {
        series.write<double>(name, v);
    });
    file.write_attribute("checksum", job_record_checksum(outcome));
    write_file_atomically(path, file.image());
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
        } else if constexpr (std::is_same_v<V, ContactLaw>) {
            const std::string law = file.string_attribute(name);
            if (law == "linear") value = ContactLaw::linear;
            else if (law == "hertz") value = ContactLaw::hertz;
            else throw std::runtime_error(where + ": attribute " + name + " is \"" + law + "\", not a contact law");
        } else if constexpr (std::is_same_v<V, OverlapModel>) {
            const std::string model = file.string_attribute(name);
            if (const auto m = overlap_model_of(model)) value = *m;
            else throw std::runtime_error(where + ": attribute " + name + " is \"" + model + "\", not an overlap model");
        } else if constexpr (std::is_same_v<V, StartKind>) {
            const std::string start = file.string_attribute(name);
            if (const auto s = start_of(start)) value = *s;
            else throw std::runtime_error(where + ": attribute " + name + " is \"" + start + "\", not a start");
        } else {
            value = file.attribute<V>(name);
        }
    });
    outcome.energy.on = file.has_attribute("energy.dissipated");
    if (outcome.energy.on)
        visit_energy(outcome.energy, [&file](const char* name, double& value) { value = file.attribute<double>(name); });
    h5::Group series = file.open_group("series");
    visit_series(outcome.series, [&series](const char* name, std::vector<double>& v) {
        v = series.open_dataset(name).read<double>();
    });
    const std::size_t n = outcome.series.t.size();
    visit_series(outcome.series, [&where, n](const char* name, const std::vector<double>& v) {
        if (v.size() != n) throw std::runtime_error(where + ": series " + name + " is not as long as series t");
    });
    // A record with a checksum is refused when a byte of any field or series changed; one
    // without (written by versions without checksums) is read as it is, and the journal
    // still checks its identity (sweep/run/journal.cpp).
    if (file.has_attribute("checksum") && file.attribute<std::uint64_t>("checksum") != checksum_of(outcome))
        throw std::runtime_error(where + ": checksum mismatch: the record was altered or damaged");
    // An older record of a finished job ran the window of run.production.
    if (!file.has_attribute("production_stop") && !outcome.failed) outcome.production_stop = "window";
    return outcome;
}

}  // namespace vibroshear
