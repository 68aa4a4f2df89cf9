// The writers of the results file's groups (sweep/io/results_file.cpp calls them in the
// order of the layout, results_schema/README.md): the units the layout spells, the table
// writer of /jobs, /points and /boundaries, and one function per group. Shared by the
// results file's source files only.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "sweep/config/config.hpp"
#include "sweep/config/job.hpp"
#include "sweep/io/h5.hpp"
#include "sweep/stats/summary.hpp"

namespace vibroshear::results_writing {

inline constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// Units of the quantities, spelled as in results_schema/README.md.
inline constexpr const char* none = "1";  // dimensionless numbers, counts, flags, identifiers
inline constexpr const char* pressure_units = "rho_p V^2";
inline constexpr const char* time_units = "d/V";
inline constexpr const char* length_units = "d";
inline constexpr const char* frequency_units = "V/d";
inline constexpr const char* velocity_units = "V";
inline constexpr const char* force_units = "rho_p V^2 d^2";
inline constexpr const char* power_units = "rho_p V^3 d^2";
inline constexpr const char* energy_units = "rho_p V^2 d^3";

// The enumerations of phase and status datasets (results_schema/README.md).
const h5::EnumType& phase_type();
const h5::EnumType& status_type();

// The attributes units and description of a dataset or group.
void describe(h5::Object& object, const char* units, const char* description);

// Writes the one-element-per-row datasets of a table (/jobs, /points), in the order
// they are called.
template <class Row> class TableWriter {
public:
    TableWriter(h5::Group& group, const std::vector<Row>& rows) : group_(group), jobs_(rows) {}

    template <class Get> void real(const char* name, const char* units, const char* description, Get get) {
        std::vector<double> values;
        values.reserve(jobs_.size());
        for (const auto& j : jobs_) values.push_back(static_cast<double>(get(j)));
        h5::Dataset ds = group_.write<double>(name, values);
        describe(ds, units, description);
    }

    template <h5::Element T, class Get>
    void integer(const char* name, const char* units, const char* description, Get get) {
        std::vector<T> values;
        values.reserve(jobs_.size());
        for (const auto& j : jobs_) values.push_back(static_cast<T>(get(j)));
        h5::Dataset ds = group_.write<T>(name, values);
        describe(ds, units, description);
    }

    template <class Get>
    void enumeration(const char* name, const h5::EnumType& type, const char* description, Get get) {
        std::vector<std::int8_t> values;
        values.reserve(jobs_.size());
        for (const auto& j : jobs_) values.push_back(static_cast<std::int8_t>(get(j)));
        h5::Dataset ds = group_.write_enum(name, values, type);
        describe(ds, none, description);
    }

    template <class Get>
    void text(const char* name, h5::StringLayout layout, const char* description, Get get) {
        std::vector<std::string> values;
        values.reserve(jobs_.size());
        for (const auto& j : jobs_) values.push_back(get(j));
        h5::Dataset ds = group_.write_strings(name, values, layout);
        describe(ds, none, description);
    }

private:
    h5::Group& group_;
    const std::vector<Row>& jobs_;
};

// The numerical settings of a job or point (the setting axes of the config vary them).
template <class Row> void write_settings(TableWriter<Row>& w) {
    using R = const Row&;
    w.template integer<std::int64_t>("particles", none, "flowing spheres N", [](R x) { return x.spec.scene.particles; });
    w.template integer<std::int64_t>("wall_nx", none, "wall spheres per row (Lx = nx d)",
                                     [](R x) { return x.spec.scene.wall_nx; });
    w.template integer<std::int64_t>("wall_ny", none, "rows of wall spheres (Ly = ny sqrt(3)/2 d)",
                                     [](R x) { return x.spec.scene.wall_ny; });
    w.real("stiffness", none, "k_n/(p d) configured (with auto_stiffness the least; k_n used: /jobs/k_n)",
           [](R x) { return x.spec.scene.stiffness; });
    w.template integer<std::int8_t>("auto_stiffness", none, "1 when scene.stiffness is auto",
                                    [](R x) { return x.spec.scene.auto_stiffness ? 1 : 0; });
    w.real("dt_fraction", none, "time step as a fraction of the contact time, dt/t_c",
           [](R x) { return x.spec.scene.dt_fraction; });
    w.real("production", time_units, "production window asked for (run.production)",
           [](R x) { return x.spec.run.production; });
}

// /jobs (results_jobs.cpp): the job table, the H histogram and the time series.
void write_job_table(h5::Group& g, const std::vector<JobSummary>& jobs);
void write_histogram(h5::Group& g, const std::vector<JobSummary>& jobs, int configured_bins);
void write_series(h5::Group& jobs_group, const std::vector<JobSummary>& jobs, const std::vector<JobOutcome>& outcomes);
// /points and /boundaries (results_points.cpp).
void write_points_table(h5::Group& g, const std::vector<PointSummary>& points);
void write_boundaries_table(h5::Group& g, const std::vector<BoundaryRow>& rows);
// /phase_diagram (results_phase_diagram.cpp): the points on the grid p x f x A.
void write_phase_diagram(h5::Group& g, const std::vector<PointSummary>& points);

}  // namespace vibroshear::results_writing
