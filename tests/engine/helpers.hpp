// Small builders shared by the engine tests.
#pragma once

#include "engine/random.hpp"
#include "engine/scene.hpp"
#include "engine/system.hpp"

namespace vibroshear::testing {

inline Scene scene_with(double restitution, double dt_fraction, double pressure = 1.0) {
    SceneParams p;
    p.restitution = restitution;
    p.dt_fraction = dt_fraction;
    p.pressure = pressure;
    p.particles = 2;
    return make_scene(p);
}

inline ParticleState particles(std::initializer_list<std::array<double, 6>> list) {
    ParticleState s;
    for (const auto& a : list) {
        s.x.push_back(a[0]); s.y.push_back(a[1]); s.z.push_back(a[2]);
        s.vx.push_back(a[3]); s.vy.push_back(a[4]); s.vz.push_back(a[5]);
    }
    return s;
}

// A small sheared layer on a vibrating plane (800 spheres, 10 x 8 walls, soft contacts
// so that it moves fast enough for many list rebuilds in a short test).
inline SceneParams vibrated_layer(double restitution = 0.9) {
    SceneParams p;
    p.particles = 800;
    p.wall_nx = 10;
    p.wall_ny = 8;
    p.restitution = restitution;
    p.frequency = 0.5;
    p.amplitude = 1.0;
    p.pressure = 1.0;
    p.stiffness = 1e3;
    return p;
}

// n spheres at uniformly random positions (overlaps allowed) in the box, z in [zlo, zhi].
inline ParticleState random_particles(int n, const Scene& s, double zlo, double zhi, double speed, std::uint64_t seed) {
    Random rng(seed);
    ParticleState p;
    for (int i = 0; i < n; ++i) {
        p.x.push_back(rng.uniform(0, s.Lx)); p.y.push_back(rng.uniform(0, s.Ly)); p.z.push_back(rng.uniform(zlo, zhi));
        p.vx.push_back(rng.uniform(-speed, speed)); p.vy.push_back(rng.uniform(-speed, speed));
        p.vz.push_back(rng.uniform(-speed, speed));
    }
    return p;
}

}  // namespace vibroshear::testing
