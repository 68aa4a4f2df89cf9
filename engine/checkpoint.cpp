// System: checkpoints (docs/model.md §7). save() copies the state as it is; restore()
// rebuilds the lists from the saved references, so that a restored system continues bit
// for bit as one never saved.
#include "engine/system.hpp"

#include <stdexcept>

namespace vibroshear {

SystemState System::save() const {
    SystemState s;
    s.step = step_;
    s.x = x_; s.y = y_; s.z = z_; s.vx = vx_; s.vy = vy_; s.vz = vz_; s.fx = fx_; s.fy = fy_; s.fz = fz_;
    s.top_z = planes_.top_z; s.top_vz = planes_.top_vz;
    s.Fx_top = Fx_top_; s.Fz_top = Fz_top_; s.Fz_bottom = Fz_bottom_;
    s.rebuilds = rebuilds_;
    s.lists = true;
    s.skin = skin_;
    s.top_wrap = planes_.top_wrap;
    s.x_ref = x_ref_; s.y_ref = y_ref_; s.z_ref = z_ref_;
    s.bottom_z_ref = bottom_z_ref_; s.top_z_ref = top_z_ref_; s.top_x_ref = top_x_ref_;
    for (auto* v : {&s.x_contact, &s.y_contact, &s.z_contact}) v->resize(n_);
    for (int i = 0; i < n_; ++i) {
        s.x_contact[i] = cref_[i][0]; s.y_contact[i] = cref_[i][1]; s.z_contact[i] = cref_[i][2];
    }
    s.contact_margin = contact_.margin;
    s.max_overlap = max_overlap_;
    s.contact_builds = contact_.builds;
    s.energy_on = energy_on_;
    s.energy = energy_;
    if (dispersed_) s.diameter = diameter_;
    if (friction_) {
        s.tag = tag_;
        for (auto* v : {&s.wx, &s.wy, &s.wz, &s.tx, &s.ty, &s.tz}) v->resize(n_);
        for (int i = 0; i < n_; ++i) {
            s.wx[i] = spin_[i].drift[0]; s.wy[i] = spin_[i].drift[1]; s.wz[i] = spin_[i].drift[2];
            const Vec4& t = force_torque_[i].t;
            s.tx[i] = t[0]; s.ty[i] = t[1]; s.tz[i] = t[2];
        }
        for (const ContactHistory& h : histories()) {
            s.history_key.push_back(h.key);
            s.history_x.push_back(h.x); s.history_y.push_back(h.y); s.history_z.push_back(h.z);
        }
    }
    return s;
}

void System::restore(const SystemState& s) {
    const auto n = static_cast<std::size_t>(n_);
    if (s.x.size() != n) throw std::invalid_argument("checkpoint holds a different number of spheres");
    for (const auto* v : {&s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.fx, &s.fy, &s.fz})
        if (v->size() != n) throw std::invalid_argument("checkpoint: state arrays of unequal length");
    if (s.lists)
        for (const auto* v : {&s.x_ref, &s.y_ref, &s.z_ref, &s.x_contact, &s.y_contact, &s.z_contact})
            if (v->size() != n) throw std::invalid_argument("checkpoint: list references of the wrong length");
    if (friction_) {
        if (!s.lists) throw std::invalid_argument("checkpoint: a frictional state needs its lists' references");
        if (s.tag.size() != n) throw std::invalid_argument("checkpoint: a frictional scene, but the state holds no spins (saved without friction?)");
        for (const auto* v : {&s.wx, &s.wy, &s.wz, &s.tx, &s.ty, &s.tz})
            if (v->size() != n) throw std::invalid_argument("checkpoint: spin or torque arrays of the wrong length");
        for (const auto* v : {&s.history_x, &s.history_y, &s.history_z})
            if (v->size() != s.history_key.size()) throw std::invalid_argument("checkpoint: contact histories of unequal length");
        tag_ = s.tag;
        for (int i = 0; i < n_; ++i) {
            spin_[i].drift = Vec4{s.wx[i], s.wy[i], s.wz[i], 0.0};
            force_torque_[i].t = Vec4{s.tx[i], s.ty[i], s.tz[i], 0.0};
            spin_[i].predicted = spin_[i].drift;  // set again from the torques by the next run's first half kick
        }
    } else if (!s.tag.empty()) {
        throw std::invalid_argument("checkpoint: a frictional state, but the scene is frictionless");
    }
    if (dispersed_) {
        if (s.diameter.size() != n) throw std::invalid_argument("checkpoint: a scene with size dispersity, but the state holds no diameters");
        diameter_ = s.diameter;  // in the saved spheres' order (pack_state sets the masses from them)
    } else if (!s.diameter.empty()) {
        throw std::invalid_argument("checkpoint: a state with size dispersity, but the scene has none");
    }
    step_ = s.step;
    x_ = s.x; y_ = s.y; z_ = s.z; vx_ = s.vx; vy_ = s.vy; vz_ = s.vz; fx_ = s.fx; fy_ = s.fy; fz_ = s.fz;
    reset_dashpot_velocities();
    update_speed_bound();
    planes_.top_z = s.top_z;
    planes_.top_vz = s.top_vz;
    planes_.top_vz_predicted = planes_.top_vz;
    Fx_top_ = s.Fx_top; Fz_top_ = s.Fz_top; Fz_bottom_ = s.Fz_bottom;
    energy_on_ = s.energy_on;
    energy_ = s.energy;
    if (!s.lists) {
        // A state without the lists' references, saved right after a list build: its
        // positions are wrapped and in cell order already, so rebuilding gives the lists
        // it had.
        planes_.move_to(scene_, step_);
        rebuild_neighbours();
        rebuilds_ = s.rebuilds;
        return;
    }
    planes_.top_wrap = s.top_wrap;
    planes_.move_to(scene_, step_);
    skin_ = s.skin;
    x_ref_ = s.x_ref; y_ref_ = s.y_ref; z_ref_ = s.z_ref;
    bottom_z_ref_ = s.bottom_z_ref; top_z_ref_ = s.top_z_ref; top_x_ref_ = s.top_x_ref;
    // The cells of the Verlet build: its reference positions are in cell order already
    // (they were sorted then), so sorting them again is the identity.
    const std::vector<int>& order = list_.sort_by_cell(x_ref_, y_ref_, z_ref_, scene_.Lx, scene_.Ly, scene_.max_diameter + skin_);
    for (int k = 0; k < n_; ++k)
        if (order[k] != k) throw std::invalid_argument("checkpoint: the list's reference positions are not in cell order");
    build_from_references();
    // The contact list from the positions of its own build, then the current ones.
    pack_state();
    for (int i = 0; i < n_; ++i) rec_[i].r = Vec4{s.x_contact[i], s.y_contact[i], s.z_contact[i], 0.0};
    build_contacts(s.contact_margin);
    for (int i = 0; i < n_; ++i) rec_[i].r = Vec4{x_[i], y_[i], z_[i], 0.0};
    set_reach_pads();
    if (friction_) {
        HistoryMap by_key;
        for (std::size_t k = 0; k < s.history_key.size(); ++k)
            by_key.emplace(s.history_key[k], Vec4{s.history_x[k], s.history_y[k], s.history_z[k], static_cast<double>(step_)});
        set_histories(by_key);
    }
    max_overlap_ = s.max_overlap;
    rebuilds_ = s.rebuilds;
    contact_.builds = s.contact_builds;
}

}  // namespace vibroshear
