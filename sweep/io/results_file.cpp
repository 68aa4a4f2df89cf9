// The results file: every group written in the order of its layout (results_schema/README.md
// and, for vibroshear.validate, results_schema/results_layout.json) by the writers of
// results_tables.hpp, under the root attributes; opened and checked for reading.
#include "sweep/io/results_file.hpp"

#include <stdexcept>
#include <string>

#include "sweep/io/h5.hpp"
#include "sweep/io/io_error.hpp"
#include "sweep/io/results_tables.hpp"

#include "vibroshear_version.hpp"  // generated: VIBROSHEAR_VERSION, VIBROSHEAR_GIT_COMMIT

namespace vibroshear {

namespace results_writing {

const h5::EnumType& phase_type() {
    static const h5::EnumType type{
        {{"none", -1}, {"no_weakening", 0}, {"weakening", 1}, {"superlubric", 2}, {"undetermined", 3}}};
    return type;
}

const h5::EnumType& status_type() {
    static const h5::EnumType type{{{"ok", 0}, {"drifting", 1}, {"failed", 2}}};
    return type;
}

void describe(h5::Object& object, const char* units, const char* description) {
    object.write_attribute("units", units);
    object.write_attribute("description", description);
}

}  // namespace results_writing

using namespace results_writing;

namespace {

constexpr const char* units_text = "d = rho_p = V = 1; time d/V; pressure rho_p V^2; force rho_p V^2 d^2";

// The row index 0 .. n-1 of a table as its dimension scale `name`, attached to every
// one-dimensional dataset of length n and to the first dimension of the 2-D ones, so that
// netCDF readers (xarray, pandas through it) open the group as one table.
void index_scale(h5::Group& g, const char* name, std::size_t n, const char* description) {
    std::vector<std::int64_t> index(n);
    for (std::size_t i = 0; i < n; ++i) index[i] = static_cast<std::int64_t>(i);
    const std::vector<std::string> members = g.members();
    h5::Dataset scale = g.write<std::int64_t>(name, index);
    describe(scale, none, description);
    scale.make_scale(name);
    for (const std::string& m : members) {
        if (!g.is_dataset(m)) continue;
        h5::Dataset ds = g.open_dataset(m);
        if (ds.is_scale()) continue;
        const auto dims = ds.dims();
        if (!dims.empty() && dims.size() <= 2 && dims[0] == n) ds.attach_scale(scale, 0);
    }
}

// /summary: the fit of mu = c/u and the counts of jobs and points, as attributes.
void write_summary(h5::Group& g, const SweepConfig& config, const SweepSummary& summary) {
    g.write_attribute("description", "sweep-level results: fit of mu = c/u over the points, job and point counts");
    g.write_attribute("fit_c", summary.fit.c);
    g.write_attribute("fit_c_err", summary.fit.c_err);
    g.write_attribute("fit_points", static_cast<std::int64_t>(summary.fit.points));
    g.write_attribute("fit_chi2_per_dof", summary.fit.chi2_per_dof);
    g.write_attribute("fit_gamma_min", config.analysis.fit_gamma_min);
    g.write_attribute("jobs", static_cast<std::int64_t>(summary.jobs.size()));
    g.write_attribute("finished", static_cast<std::int64_t>(summary.finished));
    g.write_attribute("drifting", static_cast<std::int64_t>(summary.drifting));
    g.write_attribute("failed", static_cast<std::int64_t>(summary.failed));
    g.write_attribute("phase_compared", static_cast<std::int64_t>(summary.phase_compared));
    g.write_attribute("phase_agree", static_cast<std::int64_t>(summary.phase_agree));
    g.write_attribute("phase_undetermined", static_cast<std::int64_t>(summary.undetermined));
    g.write_attribute("points", static_cast<std::int64_t>(summary.points.size()));
    g.write_attribute("replicas", static_cast<std::int64_t>(config.replicas));
    g.write_attribute("reference_replicas", static_cast<std::int64_t>(config.reference_replicas));
    if (config.adaptive()) {  // adaptive sweeps only (run.replicas {min, max}, grid.refine)
        g.write_attribute("replicas_max", static_cast<std::int64_t>(config.replicas_max));
        g.write_attribute("bistable", static_cast<std::int64_t>(summary.bistable));
    }
}

}  // namespace

void write_results(const std::filesystem::path& path, const SweepConfig& config, const SweepSummary& summary,
                   const std::vector<JobOutcome>& outcomes, const Provenance& provenance) {
    h5::File file = h5::File::create(path);
    file.write_attribute("program", "vibroshear");
    file.write_attribute("version", VIBROSHEAR_VERSION);
    file.write_attribute("git_commit", VIBROSHEAR_GIT_COMMIT);
    file.write_attribute("config", config.resolved.dump(2));
    file.write_attribute("units", units_text);
    file.write_attribute("layout_version", static_cast<std::int64_t>(results_layout_version));
    file.write_attribute("created", utc_now());
    file.write_attribute("host", host_name());
    file.write_attribute("command_line", provenance.command_line);
    file.write_attribute("threads", static_cast<std::int64_t>(provenance.threads));
    file.write_attribute("build", VIBROSHEAR_BUILD);
    if (!provenance.derived_from.empty()) file.write_attribute("derived_from", provenance.derived_from);

    h5::Group jobs = file.create_group("jobs");
    jobs.write_attribute("description", "one element per job, in grid order");
    write_job_table(jobs, summary.jobs);
    write_histogram(jobs, summary.jobs, config.run.histogram_bins);
    index_scale(jobs, "job", summary.jobs.size(), "row index of the job (dimension scale of the table)");
    if (config.output.time_series) write_series(jobs, summary.jobs, outcomes);

    h5::Group points = file.create_group("points");
    points.write_attribute("description", "one element per state point (its replicas combined), in grid order");
    write_points_table(points, summary.points);
    index_scale(points, "point", summary.points.size(), "row index of the state point (dimension scale of the table)");

    h5::Group boundaries = file.create_group("boundaries");
    boundaries.write_attribute("description",
                               "one element per (settings, p, A) with vibrated points and phase boundary: the bracket "
                               "of the boundary's first crossing in u");
    write_boundaries_table(boundaries, summary.boundaries);
    index_scale(boundaries, "row", summary.boundaries.size(), "row index (dimension scale of the table)");

    h5::Group diagram = file.create_group("phase_diagram");
    write_phase_diagram(diagram, summary.points);
    h5::Group sum = file.create_group("summary");
    write_summary(sum, config, summary);
    file.flush();
}

h5::File open_results(const std::filesystem::path& path) {
    h5::File file = h5::File::open_read(path);
    if (!file.has_attribute("program") || file.string_attribute("program") != "vibroshear" ||
        !file.has_attribute("layout_version"))
        throw std::runtime_error(path.string() +
                                 " is not a vibroshear results file (root attributes program, layout_version)");
    if (file.attribute<std::int64_t>("layout_version") != results_layout_version)
        throw std::runtime_error(path.string() + ": unsupported results layout (layout_version is not " +
                                 std::to_string(results_layout_version) + ")");
    return file;
}

void write_results_atomically(const std::filesystem::path& path, const SweepConfig& config,
                              const SweepSummary& summary, const std::vector<JobOutcome>& outcomes,
                              const Provenance& provenance) {
    // An error writing the file is an I/O error (no space, folder gone...): the temporary
    // file goes, the previous results file stays as it was.
    write_atomically(path, [&](const std::filesystem::path& tmp) {
        try {
            write_results(tmp, config, summary, outcomes, provenance);
        } catch (const IoError&) {
            throw;
        } catch (const std::exception& e) {
            throw IoError("cannot write the results file " + tmp.string() + ": " + e.what());
        }
    });
}

nlohmann::json read_results_config(const std::filesystem::path& path) {
    h5::File file = open_results(path);
    try {
        return nlohmann::json::parse(file.string_attribute("config"));
    } catch (const nlohmann::json::parse_error& e) {
        throw std::runtime_error(path.string() + ": attribute config is not valid JSON: " + e.what());
    }
}

}  // namespace vibroshear
