#include "sweep/snapshot.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "sweep/checkpoint.hpp"
#include "sweep/grid.hpp"

namespace vibroshear {

std::filesystem::path snapshot_folder(const std::filesystem::path& results) {
    return std::filesystem::path(results.string() + ".snapshots");
}

std::filesystem::path snapshot_path(const std::filesystem::path& results, std::uint64_t job_id, double t) {
    char name[64];
    std::snprintf(name, sizeof name, "%s_t%09.3f.xyz", id_hex(job_id).c_str(), t);
    return snapshot_folder(results) / name;
}

void write_snapshot(const std::filesystem::path& path, const System& s, double t) {
    const Scene& sc = s.scene();
    const WallLattice& lat = s.lattice();
    std::ostringstream os;
    os.precision(10);
    const double Lz = s.top_z() + 1.0;
    os << s.size() + 2 * lat.size() << "\n";
    os << "Lattice=\"" << sc.Lx << " 0 0 0 " << sc.Ly << " 0 0 0 " << Lz << "\" "
       << "Properties=species:S:1:pos:R:3:radius:R:1:velo:R:3 Time=" << t << " pbc=\"T T F\" p="
       << sc.params.pressure << " f=" << sc.params.frequency << " A=" << sc.params.amplitude << "\n";
    auto wrap = [](double v, double L) { return v - L * std::floor(v / L); };
    for (int i = 0; i < s.size(); ++i)
        os << "grain " << wrap(s.x()[i], sc.Lx) << ' ' << wrap(s.y()[i], sc.Ly) << ' ' << s.z()[i] << " 0.5 "
           << s.vx()[i] << ' ' << s.vy()[i] << ' ' << s.vz()[i] << "\n";
    const double vb = sc.omega * sc.params.amplitude * std::cos(sc.omega * s.time());
    for (int j = 0; j < lat.ny(); ++j)
        for (int i = 0; i < lat.nx(); ++i) {
            const WallSite b = lat.site(i, j, 0.0), top = lat.site(i, j, s.top_x());
            os << "bottom " << b.x << ' ' << b.y << ' ' << s.bottom_z() << " 0.5 0 0 " << vb << "\n";
            os << "top " << wrap(top.x, sc.Lx) << ' ' << top.y << ' ' << s.top_z() << " 0.5 " << sc.params.shear_speed
               << " 0 " << s.top_vz() << "\n";
        }
    write_file_atomically(path, os.str());
}

}  // namespace vibroshear
