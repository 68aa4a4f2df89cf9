// Snapshots: one extended XYZ trajectory per job, at the times the config asks for
// (see snapshot.hpp).
#include "sweep/run/snapshot.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "sweep/io/io_error.hpp"
#include "sweep/run/job_runner.hpp"
#include "sweep/run/journal.hpp"

namespace vibroshear {

std::filesystem::path snapshot_folder(const std::filesystem::path& results) {
    return std::filesystem::path(results.string() + ".snapshots");
}

std::filesystem::path snapshot_path(const std::filesystem::path& results, const JobSpec& j, bool with_settings) {
    char name[200];
    std::snprintf(name, sizeof name, "p%g_f%g_A%g_r%d", j.scene.pressure, j.scene.frequency, j.scene.amplitude,
                  j.replica);
    std::string file = name;
    if (with_settings) {
        std::snprintf(name, sizeof name, "_N%d_k%g_dt%g_w%g", j.scene.particles, j.scene.stiffness,
                      j.scene.dt_fraction, j.run.production);
        file += name;
    }
    return snapshot_folder(results) / (file + ".xyz");
}

namespace {

// The frames of a trajectory whose Time is before t, as text.
std::string frames_before(const std::filesystem::path& path, double t) {
    std::ifstream in(path);
    if (!in) return {};
    std::string kept, count, comment, line;
    while (std::getline(in, count)) {
        if (count.empty()) continue;
        if (!std::getline(in, comment)) break;
        long n = 0;
        try {
            n = std::stol(count);
        } catch (const std::exception&) {
            break;  // not a frame: stop here
        }
        std::string body;
        bool whole = true;
        for (long i = 0; i < n; ++i) {
            if (!std::getline(in, line)) {
                whole = false;
                break;
            }
            body += line + '\n';
        }
        if (!whole) break;
        const auto at = comment.find(" Time=");
        const double time = at == std::string::npos ? 0.0 : std::strtod(comment.c_str() + at + 6, nullptr);
        if (!(time < t - 1e-9)) break;  // this frame and later ones are rewritten
        kept += count + '\n' + comment + '\n' + body;
    }
    return kept;
}

}  // namespace

void write_snapshot(const std::filesystem::path& path, const System& s, const JobSpec& job, double requested,
                    double t) {
    const Scene& sc = s.scene();
    const WallLattice& lat = s.lattice();
    std::ostringstream os;
    os.precision(10);
    // The box: periodic in x and y; along z from the bottom of the vibrating plane's spheres
    // to the top of the shearing plane's (every sphere of a healthy job lies inside).
    const double z0 = s.bottom_z() - 0.5;
    const double Lz = s.top_z() + 0.5 - z0;
    os << s.size() + 2 * lat.size() << "\n";
    os << "Lattice=\"" << sc.Lx << " 0 0 0 " << sc.Ly << " 0 0 0 " << Lz << "\" Origin=\"0 0 " << z0 << "\" "
       << "Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3:masses:R:1:momenta:R:3 Time=" << t
       << " Time_requested=" << requested << " pbc=\"T T F\" p="
       << sc.params.pressure << " f=" << sc.params.frequency << " A=" << sc.params.amplitude
       << " replica=" << job.replica << " species_roles=\"" << grain_species << " grain, " << bottom_species
       << " vibrating plane (bottom), " << top_species << " shearing plane (top)\" units=\"d, d/V, V\" "
       << "mass_units=\"rho_p d^3\" momentum_units=\"rho_p d^3 V\"\n";
    auto wrap = [](double v, double L) { return v - L * std::floor(v / L); };
    // velo, masses, momenta of a sphere of mass m moving at (vx, vy, vz).
    auto motion = [&os](double m, double vx, double vy, double vz) {
        os << ' ' << vx << ' ' << vy << ' ' << vz << ' ' << m << ' ' << m * vx << ' ' << m * vy << ' ' << m * vz;
    };
    for (int i = 0; i < s.size(); ++i) {
        os << grain_species << ' ' << wrap(s.x()[i], sc.Lx) << ' ' << wrap(s.y()[i], sc.Ly) << ' ' << s.z()[i]
           << ' ' << (s.diameters().empty() ? 0.5 : 0.5 * s.diameters()[i]);
        motion(s.mass(i), s.vx()[i], s.vy()[i], s.vz()[i]);  // m_i = pi/6 d_i^3 (rho_p = 1)
        os << "\n";
    }
    // A wall sphere (diameter d) has the mass of a grain of diameter d, pi/6; its plane
    // moves as one rigid body at the velocity written.
    const double vb = sc.omega > 0.0 ? sc.vibration_vz(s.time()) : 0.0;
    for (int j = 0; j < lat.ny(); ++j)
        for (int i = 0; i < lat.nx(); ++i) {
            const WallSite b = lat.site(i, j, 0.0), top = lat.site(i, j, s.top_x());
            os << bottom_species << ' ' << b.x << ' ' << b.y << ' ' << s.bottom_z() << " 0.5";
            motion(sc.mass, 0.0, 0.0, vb);
            os << "\n" << top_species << ' ' << wrap(top.x, sc.Lx) << ' ' << top.y << ' ' << s.top_z() << " 0.5";
            motion(sc.mass, sc.params.shear_speed, 0.0, s.top_vz());
            os << "\n";
        }
    write_file_atomically(path, frames_before(path, t) + os.str());
}

void check_snapshot_times(const SweepConfig& config, const std::vector<JobSpec>& jobs) {
    const auto& times = config.output.snapshot_times;
    if (times.empty()) return;
    for (const JobSpec& j : jobs) {
        const JobPlan plan = plan_job(make_scene(j.scene), j.run);
        const double window = static_cast<double>(plan.max_samples * plan.steps_per_sample) * plan.dt;
        for (std::size_t k = 0; k < times.size(); ++k)
            if (times[k] > window * (1 + 1e-12)) {
                char text[400];
                std::snprintf(text, sizeof text,
                              "output.snapshots[%zu]: %g d/V is past the production window of %s (%.6g d/V%s; "
                              "snapshot times count from the start of production, at most the window)",
                              k, times[k], describe_job(j).c_str(), window,
                              plan.adaptive ? ", run.max_production rounded to whole periods"
                                            : ", run.production rounded to whole periods");
                throw ConfigError(text);
            }
    }
}

}  // namespace vibroshear
