// The two bumpy planes (docs/model.md §1): the vibrating plane (bottom) in its
// prescribed motion z = A sin(omega t) (Scene::vibration_z), and the shearing plane (top), a rigid body of
// mass M = Nw m moving at V along x and freely along z under the load p Lx Ly and the
// grains' force. Each carries a WallLattice of wall spheres, whose records follow the
// flowing spheres' in the pair loop (engine/records.hpp). Header only: the hot loop
// (engine/run.cpp) calls these once per step.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "engine/records.hpp"
#include "engine/scene.hpp"
#include "engine/wall_lattice.hpp"

namespace vibroshear {

struct Planes {
    double bottom_z = 0, bottom_vz = 0;  // the vibrating plane's height and velocity
    double top_z = 0, top_vz = 0;        // the shearing plane's height and z velocity
    double top_vz_predicted = 0;         // its predicted full-step z velocity (its wall spheres' dashpot velocity)
    double top_x = 0;                    // its x, less top_wrap
    double top_wrap = 0;                 // whole periods Lx taken off its x at the last list build
    std::vector<double> wall_x, wall_y;  // wall sphere w of a plane at (wall_x[w] + its x, wall_y[w])

    // The wall spheres' in-plane sites of the lattice at x = 0.
    void set_sites(const WallLattice& lattice) {
        for (int w = 0; w < lattice.size(); ++w) {
            const WallSite s = lattice.site(w % lattice.nx(), w / lattice.nx(), 0.0);
            wall_x.push_back(s.x);
            wall_y.push_back(s.y);
        }
    }

    // The prescribed motion at step `step`: the vibrating plane's z and velocity, the
    // shearing plane's x.
    void move_to(const Scene& scene, std::int64_t step) {
        const double t = static_cast<double>(step) * scene.dt;
        if (scene.omega > 0.0) {
            bottom_z = scene.vibration_z(t);
            bottom_vz = scene.vibration_vz(t);
        }
        top_x = scene.params.shear_speed * t - top_wrap;
    }

    // Whole periods off the shearing plane's x at step `step` (at a list build, as the
    // spheres' positions are wrapped into the box).
    void wrap(const Scene& scene, std::int64_t step) {
        const double vt = scene.params.shear_speed * (static_cast<double>(step) * scene.dt);
        top_wrap = scene.Lx * std::floor(vt / scene.Lx);
        top_x = vt - top_wrap;
    }

    // The faster plane's speed, the shearing one at z velocity vz.
    double speed(const Scene& scene, double vz) const {
        return std::max(std::abs(bottom_vz), std::hypot(scene.params.shear_speed, vz));
    }

    // The shearing plane's equation of motion in velocity Verlet, under the grains' force
    // Fz_top, the load and (Gravity) its weight plane_weight: the first half kick and the
    // drift (kick_drift), and the second half kick (kick); half_inv_M = dt / (2 M).
    // Every rounding is written out (explicit fma, no contraction into FMAs left to the
    // compiler), so that the plane's motion is the same whatever code is compiled around
    // it (with or without the energy account).
    template <bool Gravity>
    [[gnu::optimize("fp-contract=off")]] void kick_drift(const Scene& scene, double Fz_top, double half_inv_M,
                                                          double plane_weight) {
        if constexpr (Gravity) {
            const double kick = half_inv_M * ((Fz_top - scene.load) - plane_weight);
            top_vz += kick;
            top_vz_predicted = top_vz + kick;
            top_z += scene.dt * top_vz;
        } else {
            const double force = Fz_top - scene.load;
            top_vz = std::fma(half_inv_M, force, top_vz);
            top_vz_predicted = std::fma(half_inv_M, force, top_vz);
            top_z = std::fma(scene.dt, top_vz, top_z);
        }
    }
    template <bool Gravity>
    [[gnu::optimize("fp-contract=off")]] void kick(const Scene& scene, double Fz_top, double half_inv_M,
                                                    double plane_weight) {
        const double force = Gravity ? (Fz_top - scene.load) - plane_weight : Fz_top - scene.load;
        top_vz = std::fma(half_inv_M, force, top_vz);
    }

    // The wall spheres' records at step `step` (after the first `n` records, the flowing
    // spheres'): the vibrating plane's, then the shearing plane's, at the position and
    // velocity of their plane (the shearing plane's predicted velocity, as the flowing
    // spheres' dashpot velocities). With friction also their drift velocities in `vel`:
    // the planes' velocities over the last drift (the tangential springs' stretch).
    void place_walls(const Scene& scene, std::int64_t step, int n, PairRecord* records, Vec4* vel,
                     bool friction) const {
        const int nw = static_cast<int>(wall_x.size());
        PairRecord* __restrict bottom = records + n;
        PairRecord* __restrict top = bottom + nw;
        const Vec4 ub = {0.0, 0.0, bottom_vz, 0.0}, ut = {scene.params.shear_speed, 0.0, top_vz_predicted, 0.0};
        const double pad_b = reach_pad(&ub[0], scene.dt), pad_t = reach_pad(&ut[0], scene.dt);
        for (int w = 0; w < nw; ++w) {
            bottom[w].r = Vec4{wall_x[w], wall_y[w], bottom_z, pad_b};
            bottom[w].u = ub;
            top[w].r = Vec4{wall_x[w] + top_x, wall_y[w], top_z, pad_t};
            top[w].u = ut;
        }
        if (friction) {
            const double t = static_cast<double>(step) * scene.dt - 0.5 * scene.dt;
            const Vec4 vb = {0.0, 0.0, scene.omega > 0.0 ? scene.vibration_vz(t) : 0.0, 0.0};
            const Vec4 vt = {scene.params.shear_speed, 0.0, top_vz, 0.0};
            for (int w = 0; w < nw; ++w) {
                vel[n + w] = vb;
                vel[n + nw + w] = vt;
            }
        }
    }
};

}  // namespace vibroshear
