// Conservation laws with e_n = 1: energy of a dilute elastic gas between planes at rest,
// momentum of a gas that touches no plane.
#include <doctest/doctest.h>

#include <cmath>

#include "helpers.hpp"

using namespace vibroshear;
using namespace vibroshear::testing;

namespace {

ParticleState non_overlapping_gas(const Scene& s, int n, double zlo, double zhi, double speed, std::uint64_t seed) {
    Random rng(seed);
    ParticleState p;
    while (static_cast<int>(p.x.size()) < n) {
        const double x = rng.uniform(0, s.Lx), y = rng.uniform(0, s.Ly), z = rng.uniform(zlo, zhi);
        bool free = true;
        for (std::size_t j = 0; j < p.x.size() && free; ++j) {
            double dx = x - p.x[j], dy = y - p.y[j];
            dx -= s.Lx * std::round(dx / s.Lx);
            dy -= s.Ly * std::round(dy / s.Ly);
            const double dz = z - p.z[j];
            free = dx * dx + dy * dy + dz * dz >= 1.0;
        }
        if (!free) continue;
        p.x.push_back(x); p.y.push_back(y); p.z.push_back(z);
        p.vx.push_back(rng.uniform(-speed, speed)); p.vy.push_back(rng.uniform(-speed, speed));
        p.vz.push_back(rng.uniform(-speed, speed));
    }
    return p;
}

Scene elastic_scene() {
    SceneParams p;
    p.restitution = 1.0;
    p.shear_speed = 0.0;  // planes at rest
    p.particles = 300;
    return make_scene(p);
}

}  // namespace

TEST_CASE("a dilute elastic gas between planes at rest keeps its energy within 1e-4 over 1e5 steps") {
    const Scene s = elastic_scene();
    System sys(s, non_overlapping_gas(s, 300, 1.0, 19.0, 1.0, 7), 20.0, true);
    const double e0 = sys.kinetic_energy() + sys.elastic_energy();
    double worst = 0.0;
    int wall_hits = 0;
    for (int block = 0; block < 100; ++block) {
        StepSums sums;
        sys.advance(1000, sums);
        if (sums.max_overlap > 0) ++wall_hits;
        worst = std::max(worst, std::abs(sys.kinetic_energy() + sys.elastic_energy() - e0) / e0);
    }
    CAPTURE(worst);
    CHECK(worst < 1e-4);
    CHECK(wall_hits > 50);  // collisions happened all along
    CHECK(sys.step() == 100000);
}

TEST_CASE("a gas that touches no plane conserves momentum to round-off") {
    const Scene s = elastic_scene();
    // Tall box; the gas starts in the middle and cannot reach a plane in the time run.
    System sys(s, non_overlapping_gas(s, 300, 30.0, 40.0, 0.5, 11), 70.0, true);
    const Eigen::Vector3d p0 = sys.momentum();
    StepSums sums;
    sys.advance(20000, sums);  // t = 6.4 d/V: at most 3.2 d of travel at the initial speeds
    CHECK(sums.max_overlap > 0.0);  // grains did collide
    CHECK(sys.bottom_pairs().particle.empty());
    CHECK(sys.top_pairs().particle.empty());
    const Eigen::Vector3d dp = sys.momentum() - p0;
    const double scale = s.mass * 0.5 * 300;  // sum of |p| at most
    CAPTURE(dp.transpose());
    CHECK(dp.norm() < 1e-13 * scale);
}
