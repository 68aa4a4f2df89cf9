// System: start-up (both constructors), the dispersity sizes and the records the hot
// loop reads (pack_state, unpack_state). The rest of the class by role: see system.hpp.
#include "engine/system.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "engine/placement.hpp"

namespace vibroshear {

System::System(const Scene& scene)
    : scene_(scene), lattice_(scene.params.wall_nx, scene.params.wall_ny),
      pair_law_{scene.k_n, scene.c_pp, scene.dt}, wall_law_{scene.k_n, scene.c_pw, scene.dt},
      pair_hertz_{scene.k_n, scene.c_pp, scene.dt},
      wall_hertz_{scene.k_n, scene.c_pw, scene.dt}, n_(scene.params.particles), friction_(scene.params.friction > 0.0),
      pair_tangential_{scene.k_t, scene.ct_pp, scene.params.friction, scene.dt},
      wall_tangential_{scene.k_t, scene.ct_pw, scene.params.friction, scene.dt}, dispersed_(scene.params.dispersity > 0.0) {
    planes_.top_z = scene_.initial_height;
    ParticleState placed = random_placement(scene_, n_, planes_.top_z);
    x_ = std::move(placed.x);
    y_ = std::move(placed.y);
    z_ = std::move(placed.z);
    vx_ = std::move(placed.vx);
    vy_ = std::move(placed.vy);
    vz_ = std::move(placed.vz);
    if (dispersed_) diameter_ = std::move(placed.d);
    fx_.assign(n_, 0.0); fy_.assign(n_, 0.0); fz_.assign(n_, 0.0);
    start();
}

System::System(const Scene& scene, ParticleState initial, double top_z, bool top_fixed)
    : scene_(scene), lattice_(scene.params.wall_nx, scene.params.wall_ny),
      pair_law_{scene.k_n, scene.c_pp, scene.dt}, wall_law_{scene.k_n, scene.c_pw, scene.dt},
      pair_hertz_{scene.k_n, scene.c_pp, scene.dt},
      wall_hertz_{scene.k_n, scene.c_pw, scene.dt}, n_(static_cast<int>(initial.x.size())), top_fixed_(top_fixed), friction_(scene.params.friction > 0.0),
      pair_tangential_{scene.k_t, scene.ct_pp, scene.params.friction, scene.dt},
      wall_tangential_{scene.k_t, scene.ct_pw, scene.params.friction, scene.dt}, dispersed_(scene.params.dispersity > 0.0) {
    for (auto* v : {&initial.y, &initial.z, &initial.vx, &initial.vy, &initial.vz})
        if (static_cast<int>(v->size()) != n_) throw std::invalid_argument("ParticleState: arrays of unequal length");
    if (dispersed_) {
        if (static_cast<int>(initial.d.size()) != n_)
            throw std::invalid_argument("ParticleState: a scene with size dispersity needs every sphere's diameter");
        for (const double d : initial.d)
            if (!(d >= scene.min_diameter && d <= scene.max_diameter))
                throw std::invalid_argument("ParticleState: a diameter " + std::to_string(d) + " outside the scene's [" +
                                            std::to_string(scene.min_diameter) + ", " + std::to_string(scene.max_diameter) + "]");
        diameter_ = std::move(initial.d);
    } else if (!initial.d.empty()) {
        throw std::invalid_argument("ParticleState: diameters given, but the scene has no size dispersity");
    }
    x_ = std::move(initial.x);
    y_ = std::move(initial.y);
    z_ = std::move(initial.z);
    vx_ = std::move(initial.vx);
    vy_ = std::move(initial.vy);
    vz_ = std::move(initial.vz);
    fx_.assign(n_, 0.0);
    fy_.assign(n_, 0.0);
    fz_.assign(n_, 0.0);
    planes_.top_z = top_z;
    start();
}

// What both constructors do once the spheres are placed: planes at t = 0, lists, F(0).
void System::start() {
    planes_.set_sites(lattice_);
    planes_.move_to(scene_, step_);
    reset_dashpot_velocities();
    if (friction_) {
        tag_.resize(n_);
        for (int i = 0; i < n_; ++i) tag_[i] = i;
        spin_.assign(n_ + 2 * lattice_.size(), Spin{});
    }
    planes_.top_vz_predicted = planes_.top_vz;
    update_speed_bound();
    rebuild_neighbours();
    compute_forces_now();
    unpack_state();
}

// Each sphere's mass, kicks and inertia from its diameter, and the per-record radii and
// inverse masses of the pair loop (the wall spheres: d, infinitely heavy).
void System::set_sizes() {
    const int records = n_ + 2 * lattice_.size();
    mass_.resize(n_);
    half_kick_.resize(n_);
    half_spin_kick_.resize(n_);
    record_radius_.assign(records, 0.5);
    record_inv_mass_.assign(records, 0.0);
    for (int i = 0; i < n_; ++i) {
        const double d = diameter_[i];
        mass_[i] = scene_.mass * d * d * d;
        half_kick_[i] = 0.5 * scene_.dt / mass_[i];
        half_spin_kick_[i] = 0.5 * scene_.dt / (mass_[i] * d * d / 10.0);
        record_radius_[i] = 0.5 * d;
        record_inv_mass_[i] = 1.0 / mass_[i];
    }
    const double root_m = std::sqrt(scene_.mass);
    sizes_ = {record_radius_.data(), record_inv_mass_.data(), scene_.c_pw / root_m, scene_.ct_pw / root_m};
}

void System::reset_dashpot_velocities() {
    rec_.resize(n_ + 2 * lattice_.size());
    for (int i = 0; i < n_; ++i) rec_[i].u = Vec4{vx_[i], vy_[i], vz_[i], 0.0};
}

void System::pack_state() {
    if (dispersed_) set_sizes();  // in the spheres' current order
    rec_.resize(n_ + 2 * lattice_.size());
    vel_.resize(n_ + 2 * lattice_.size());  // the wall records' entries: their planes' drift velocities (friction only)
    // (The torques, with friction, stay as they are: they follow no re-sort, being zero
    // at every one, and are set by restore.)
    if (friction_) force_torque_.resize(n_ + 2 * lattice_.size(), ForceTorque{});
    else force_.resize(n_ + 2 * lattice_.size());
    cref_.resize(n_);
    for (int i = 0; i < n_; ++i) {
        rec_[i].r = Vec4{x_[i], y_[i], z_[i], 0.0};
        vel_[i] = Vec4{vx_[i], vy_[i], vz_[i], 0.0};
        force_of(i) = Vec4{fx_[i], fy_[i], fz_[i], 0.0};
    }
    set_reach_pads();
}

// The flowing spheres' reach pads (engine/records.hpp) from their dashpot velocities,
// wherever their positions are written whole (pack_state, restore); kick_drift sets them
// with every drift, Planes::place_walls the wall records'.
void System::set_reach_pads() {
    for (int i = 0; i < n_; ++i) rec_[i].r[3] = reach_pad(&rec_[i].u[0], scene_.dt);
}

void System::unpack_state() {
    for (int i = 0; i < n_; ++i) {
        x_[i] = rec_[i].r[0]; y_[i] = rec_[i].r[1]; z_[i] = rec_[i].r[2];
        vx_[i] = vel_[i][0]; vy_[i] = vel_[i][1]; vz_[i] = vel_[i][2];
        const Vec4& f = force_of(i);
        fx_[i] = f[0]; fy_[i] = f[1]; fz_[i] = f[2];
    }
}

Eigen::Vector3d System::spin(int i) const {
    if (!friction_) return Eigen::Vector3d::Zero();
    return {spin_[i].drift[0], spin_[i].drift[1], spin_[i].drift[2]};
}

}  // namespace vibroshear
