// The state and measurement types of a System (engine/system.hpp): the spheres'
// start, the per-step sums, the energy account, the health check and the checkpoint.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/scene.hpp"

namespace vibroshear {

// Positions and velocities of the flowing spheres (one entry per sphere).
// d: their diameters, for a scene with size dispersity only (each within the scene's
// [min_diameter, max_diameter]); empty otherwise.
struct ParticleState {
    std::vector<double> x, y, z, vx, vy, vz;
    std::vector<double> d;
};

// Sums over steps of the per-step measurements (docs/model.md §3). A sample is the
// mean of every step's value over its interval: divide by `steps`.
struct StepSums {
    std::int64_t steps = 0;
    double H = 0;           // plane separation (centre layers)
    double Fx_top = 0;      // x force of the grains on the shearing plane
    double Fz_top = 0;      // z force of the grains on the shearing plane
    double Fz_bottom = 0;   // z force of the grains on the vibrating plane
    double power = 0;       // power the vibrating plane delivers to the grains, -Fz_b v_b
    double max_overlap = 0;  // the largest overlap / d over these steps (a maximum, not a sum)
};

// The energy account of a run, kept only when asked (System::start_energy_account;
// engine/energy.cpp).
// The system is the flowing spheres and the shearing plane (its z motion; its x motion
// is prescribed). What enters it: the work of the vibrating plane's contact forces on
// the spheres, the work of the load -p Lx Ly on the shearing plane, the work of what
// holds the shearing plane at V along x (against the spheres' Fx on it), and gravity's.
// What leaves it: the energy the normal dashpots (and the tangential forces) dissipate.
// What it holds: the kinetic energy (spheres, shearing plane along z, spins) and the
// elastic energy of the contacts. The works are summed over each step as the mean of the
// force at its two ends times the displacement over it (exact for velocity Verlet's
// kinetic energy); the dissipation at a step is each dashpot's (and tangential) force
// times the displacement velocity Verlet gives the step around it, v(t) dt
// (engine/run.cpp, dissipation_correction), and an ended frictional contact's spring
// energy. The imbalance is then velocity Verlet's own energy error, at the steps where
// contacts start and end (docs/model.md §3.2).
struct EnergyAccount {
    std::int64_t steps = 0;   // steps accounted
    double work_bottom = 0;   // of the vibrating plane's contact forces on the spheres
    double work_load = 0;     // of the load on the shearing plane, -p Lx Ly dz_top
    double work_shear = 0;    // of the prescribed x motion of the shearing plane, -Fx_top V dt
    double work_gravity = 0;  // of gravity on the spheres and the shearing plane (0 without)
    double dissipated = 0;    // by the dashpots and tangential forces
    double kinetic_start = 0, elastic_start = 0;  // held at the account's start
    double kinetic_end = 0, elastic_end = 0;      // held now (System::energy_account fills them)
    double input() const { return work_bottom + work_load + work_shear + work_gravity; }
    // What the balance misses: input - dissipated - (change of kinetic + elastic energy).
    double imbalance() const {
        return input() - dissipated - (kinetic_end - kinetic_start) - (elastic_end - elastic_start);
    }
};

// Whether the state is still physical (docs/model.md §7; engine/diagnostics.cpp).
struct Health {
    bool finite = true;       // every position, velocity and force finite
    int escaped = 0;          // flowing spheres whose centre is outside the planes
    double max_overlap = 0;   // largest current overlap / d
    double H = 0;
    bool ok(const Scene& s) const { return finite && escaped == 0 && max_overlap <= s.max_overlap && H > 0; }
    std::string problem(const Scene& s) const;  // empty when ok
};

// The whole dynamic state, for checkpoints (engine/checkpoint.cpp): the spheres and
// planes, and what the lists were built from (their reference positions, skin and
// margin), so that restore() rebuilds the very lists in use and a restored system
// continues bit for bit as one never saved. Saving does not touch the system (see
// System::save).
struct SystemState {
    std::int64_t step = 0;
    std::vector<double> x, y, z, vx, vy, vz, fx, fy, fz;
    double top_z = 0, top_vz = 0;
    double Fx_top = 0, Fz_top = 0, Fz_bottom = 0;
    std::int64_t rebuilds = 0;
    // The lists' references. Without them (lists false: a state saved right after a
    // list build, with no references), restore() rebuilds the lists from x ... z.
    bool lists = false;
    double skin = 0;                    // Verlet skin of the lists in use
    double top_wrap = 0;                // whole periods taken off the shearing plane's x at the last build
    std::vector<double> x_ref, y_ref, z_ref;   // positions at the last Verlet build (wrapped, in the spheres' order)
    double bottom_z_ref = 0, top_z_ref = 0, top_x_ref = 0;  // planes at that build
    std::vector<double> x_contact, y_contact, z_contact;  // positions at the contact list's build
    double contact_margin = 0;          // the margin of that build
    double max_overlap = 0;             // largest overlap at the current step
    std::int64_t contact_builds = 0;
    bool energy_on = false;             // the energy account is kept
    EnergyAccount energy;               // its sums so far
    // Frictional spheres only (empty without friction): each sphere's tag (its index at
    // the start, which names it in contact keys), its spin, and every contact's history.
    std::vector<int> tag;
    std::vector<double> wx, wy, wz;     // spins
    std::vector<double> tx, ty, tz;     // torques of the last force evaluation
    std::vector<std::uint64_t> history_key;   // System::ContactHistory::key
    std::vector<double> history_x, history_y, history_z;
    // Size dispersity only (empty without): each sphere's diameter, in the spheres' order.
    std::vector<double> diameter;
};

}  // namespace vibroshear
