// The neighbour lists against a brute-force N^2 search over periodic images, at build
// time and while particles and planes move between rebuilds.
#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <utility>

#include "helpers.hpp"

using namespace vibroshear;
using namespace vibroshear::testing;

namespace {

using PairSet = std::set<std::pair<int, int>>;

double min_image(double d, double L) { return d - L * std::round(d / L); }

PairSet brute_force_pairs(const System& s, double reach) {
    PairSet out;
    const auto x = s.x(), y = s.y(), z = s.z();
    for (int i = 0; i < s.size(); ++i)
        for (int j = i + 1; j < s.size(); ++j) {
            const double dx = min_image(x[i] - x[j], s.scene().Lx), dy = min_image(y[i] - y[j], s.scene().Ly);
            const double dz = z[i] - z[j];
            if (dx * dx + dy * dy + dz * dz < reach * reach) out.insert({i, j});
        }
    return out;
}

// Listed pairs whose listed image is closer than reach (the shift must be the right one).
PairSet listed_pairs(const System& s, double reach) {
    PairSet out;
    const auto& nl = s.neighbours();
    const auto x = s.x(), y = s.y(), z = s.z();
    for (int i = 0; i < s.size(); ++i)
        for (int k = nl.first()[i]; k < nl.first()[i + 1]; ++k) {
            const int j = nl.partner()[k];
            const double dx = x[i] - x[j] + nl.shift_x()[k] * s.scene().Lx;
            const double dy = y[i] - y[j] + nl.shift_y()[k] * s.scene().Ly;
            const double dz = z[i] - z[j];
            if (dx * dx + dy * dy + dz * dz < reach * reach) out.insert({std::min(i, j), std::max(i, j)});
        }
    return out;
}

// Wall contacts (particle, wall sphere index) closer than reach, by brute force over
// every wall sphere of a plane, and as the lists hold them.
using WallSet = std::set<std::pair<int, std::pair<long, long>>>;
WallSet brute_force_walls(const System& s, bool top, double reach) {
    WallSet out;
    const WallLattice& lat = s.lattice();
    const double x0 = top ? s.top_x() : 0.0, wz = top ? s.top_z() : s.bottom_z();
    for (int i = 0; i < s.size(); ++i)
        for (int jj = 0; jj < lat.ny(); ++jj)
            for (int ii = 0; ii < lat.nx(); ++ii) {
                const WallSite w = lat.site(ii, jj, x0);
                const double dx = min_image(s.x()[i] - w.x, lat.Lx()), dy = min_image(s.y()[i] - w.y, lat.Ly());
                const double dz = s.z()[i] - wz;
                if (dx * dx + dy * dy + dz * dz < reach * reach)
                    out.insert({i, {std::lround(1e6 * (s.x()[i] - dx)), std::lround(1e6 * (s.y()[i] - dy))}});
            }
    return out;
}
WallSet listed_walls(const System& s, bool top, double reach) {
    WallSet out;
    const auto& w = top ? s.top_pairs() : s.bottom_pairs();
    const double x0 = top ? s.top_x() : 0.0, wz = top ? s.top_z() : s.bottom_z();
    for (std::size_t k = 0; k < w.particle.size(); ++k) {
        const int i = w.particle[k];
        const double dx = s.x()[i] - (w.x[k] + x0), dy = s.y()[i] - w.y[k], dz = s.z()[i] - wz;
        if (dx * dx + dy * dy + dz * dz < reach * reach)
            out.insert({i, {std::lround(1e6 * (s.x()[i] - dx)), std::lround(1e6 * (s.y()[i] - dy))}});
    }
    return out;
}

}  // namespace

TEST_CASE("at build, the half list holds exactly the brute-force pairs within d + skin") {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
        SceneParams p;
        p.particles = 1200;
        const Scene scene = make_scene(p);
        // Dense and overlapping on purpose: every kind of image and cell boundary occurs.
        const System s(scene, random_particles(1200, scene, 0.2, 7.0, 0.0, seed), 7.2, true);
        const PairSet brute = brute_force_pairs(s, scene.cutoff);
        const PairSet listed = listed_pairs(s, scene.cutoff);
        CHECK(s.neighbours().pairs() == listed.size());  // no pair twice, no far image
        CHECK(listed == brute);
        CHECK(listed_walls(s, false, scene.cutoff) == brute_force_walls(s, false, scene.cutoff));
        CHECK(listed_walls(s, true, scene.cutoff) == brute_force_walls(s, true, scene.cutoff));
    }
}

TEST_CASE("between rebuilds, every touching pair and wall contact is listed, while planes move") {
    const Scene scene = make_scene(vibrated_layer());
    System s(scene);
    int checks = 0;
    for (int block = 0; block < 60; ++block) {
        s.advance(97);
        const PairSet touching = brute_force_pairs(s, 1.0);
        const PairSet listed = listed_pairs(s, 1.0);
        CHECK(listed == touching);
        CHECK(listed_walls(s, false, 1.0) == brute_force_walls(s, false, 1.0));
        CHECK(listed_walls(s, true, 1.0) == brute_force_walls(s, true, 1.0));
        ++checks;
    }
    CHECK(s.rebuilds() > 5);  // the lists were rebuilt while the test ran
    CHECK(s.top_x() != 0.0);
}
