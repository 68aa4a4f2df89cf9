// System: the lists the forces run over — the Verlet list of pairs
// and wall entries within d + skin (engine/neighbour_list.hpp), rebuilt when the spheres
// could have used up the skin, and the contact list below it (engine/contact_list.hpp),
// rebuilt when they could have used up its margin; both exact: a pair left out gives a
// force of exactly zero.
#include "engine/system.hpp"

#include <algorithm>
#include <cmath>

namespace vibroshear {

double System::max_speed() const {
    double m = 0.0;
    for (int i = 0; i < n_; ++i) m = std::max(m, vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i]);
    return std::sqrt(m);
}

void System::update_speed_bound() { speed_bound_ = max_speed(); }

void System::rebuild_neighbours() {
    const double Lx = scene_.Lx, Ly = scene_.Ly;
    for (int i = 0; i < n_; ++i) {
        x_[i] -= Lx * std::floor(x_[i] / Lx);
        y_[i] -= Ly * std::floor(y_[i] / Ly);
        if (x_[i] >= Lx) x_[i] -= Lx;
        if (y_[i] >= Ly) y_[i] -= Ly;
    }
    planes_.wrap(scene_, step_);
    choose_skin();
    HistoryMap histories;
    if (friction_) histories = history_by_key();
    permute(list_.sort_by_cell(x_, y_, z_, Lx, Ly, scene_.max_diameter + skin_));
    build_lists();
    if (friction_) set_histories(histories);
}

// The spheres' state in a new order (the cells' of a list build): order[k] is the index
// of the sphere that becomes sphere k.
void System::permute(const std::vector<int>& order) {
    auto& tmp = scratch_;
    tmp.resize(n_);
    for (auto* v : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &fx_, &fy_, &fz_}) {
        for (int k = 0; k < n_; ++k) tmp[k] = (*v)[order[k]];
        v->swap(tmp);
    }
    // The dashpot velocities live only in rec_ (the rest is repacked by build_lists).
    for (int c = 0; c < 3; ++c) {
        for (int k = 0; k < n_; ++k) tmp[k] = rec_[order[k]].u[c];
        for (int k = 0; k < n_; ++k) rec_[k].u[c] = tmp[k];
    }
    if (dispersed_) {
        for (int k = 0; k < n_; ++k) tmp[k] = diameter_[order[k]];
        diameter_.swap(tmp);
    }
    if (friction_) {
        std::vector<int> tags(n_);
        std::vector<Spin> spin(n_);
        for (int k = 0; k < n_; ++k) {
            tags[k] = tag_[order[k]];
            spin[k] = spin_[order[k]];
        }
        tag_.swap(tags);
        std::copy(spin.begin(), spin.end(), spin_.begin());
    }
}

// The Verlet skin of the next build: the scene's, or wider where spheres or planes are
// fast enough to use it up in fewer than about 15 steps (in a vibrated gas at 40 V the
// scene's 0.2 d lasts 4 steps, and the builds would take half the time), at most 1 d
// and what leaves three cells across the box. Only which far pairs are listed depends
// on it, not a force. A checkpoint keeps the skin in use with the lists' references.
void System::choose_skin() {
    const double fast = 30.0 * scene_.dt * std::max(max_speed(), planes_.speed(scene_, planes_.top_vz));
    const double widest =
        std::min({1.0, 0.99 * scene_.Lx / 3.0 - scene_.max_diameter, 0.99 * scene_.Ly / 3.0 - scene_.max_diameter});
    skin_ = std::max(scene_.params.skin, std::min(fast, widest));
}

void System::build_lists() {
    x_ref_ = x_; y_ref_ = y_; z_ref_ = z_;
    bottom_z_ref_ = planes_.bottom_z;
    top_z_ref_ = planes_.top_z;
    top_x_ref_ = planes_.top_x;
    build_from_references();
    pack_state();
    ++rebuilds_;
    build_contacts();
}

// The Verlet list and the wall entries from the references alone (the positions of the
// spheres, already wrapped and in cell order, and of the planes at the build, and the
// skin), so that restore() rebuilds exactly the lists a saved system used.
void System::build_from_references() {
    list_.build(x_ref_, y_ref_, z_ref_);

    // Wall contacts: the wall spheres within d + skin of each sphere, found on the
    // lattice. Each becomes an entry of the sphere's row against the wall sphere's record
    // (see Planes::place_walls), with the shift that selects the image found.
    // (The largest contact distance against a wall sphere: (d_max + d)/2, d without dispersity.)
    const double rc = 0.5 * (scene_.max_diameter + 1.0) + skin_, rc2 = rc * rc, Lx = scene_.Lx, Ly = scene_.Ly;
    const double bottom_z = bottom_z_ref_, top_z = top_z_ref_, top_x = top_x_ref_;
    const std::vector<double>& wall_x = planes_.wall_x;
    const std::vector<double>& wall_y = planes_.wall_y;
    for (WallPairs* w : {&bottom_, &top_}) {
        w->particle.clear(); w->x.clear(); w->y.clear();
    }
    verlet_.clear_walls();
    const int nw = lattice_.size();
    std::uint32_t oi = 0;
    auto add_entry = [&](const WallSite& s, int record, double record_x) {
        verlet_.add_wall(oi, static_cast<std::uint32_t>(record) * 32u,
                         static_cast<std::int8_t>(-std::lround((s.x - record_x) / Lx)),
                         static_cast<std::int8_t>(-std::lround((s.y - wall_y[s.index]) / Ly)));
    };
    for (int i = 0; i < n_; ++i) {
        oi = static_cast<std::uint32_t>(i) * 32u;
        const double db = z_ref_[i] - bottom_z, dt = top_z - z_ref_[i];
        if (std::abs(db) < rc) {
            sites_.clear();
            lattice_.sites_within(x_ref_[i], y_ref_[i], 0.0, std::sqrt(rc2 - db * db), sites_);
            for (const WallSite& s : sites_) {
                bottom_.particle.push_back(i); bottom_.x.push_back(s.x); bottom_.y.push_back(s.y);
                add_entry(s, n_ + s.index, wall_x[s.index]);
            }
        }
        if (std::abs(dt) < rc) {
            sites_.clear();
            lattice_.sites_within(x_ref_[i], y_ref_[i], top_x, std::sqrt(rc2 - dt * dt), sites_);
            for (const WallSite& s : sites_) {
                top_.particle.push_back(i); top_.x.push_back(s.x - top_x); top_.y.push_back(s.y);
                add_entry(s, n_ + nw + s.index, wall_x[s.index] + top_x);
            }
        }
    }
    // The half list in the flat form of the contact list, which build_contacts filters.
    verlet_.set_pairs(list_, n_);
}

// The contact list: a second level below the Verlet list, which the force passes run
// over: the half list's entries (pairs closer than d + skin at the Verlet build) that
// were closer than d + contact_margin at its own build, in the half list's order (about
// 80 % of them in the dense state, where most neighbours are near misses within 0.005 d),
// then every wall entry.
//
// Exactness: a listed pair interacts only while it overlaps or is within the dashpot's
// half-step reach, r < d + dt speed_bound (|v_n| <= 2 speed_bound; contact_law.hpp); a
// left-out pair then yields a force of exactly zero. A pair left out was at least
// d + margin apart at the build (margin: contact_margin, or 8 dt speed_bound if larger,
// see ContactList::margin), so it cannot be within reach while
// 2 max_displacement + dt speed_bound < margin, max_displacement being the
// largest displacement of a sphere since the build (run() tracks it against cref_;
// the build keeps a relative 1e-12 more, against rounding). run() rebuilds the contact
// list as soon as that bound fails, and every Verlet build rebuilds it. It is a pure
// function of the positions, the half list and the margin at its build, which a
// checkpoint keeps (SystemState), so resumed runs continue bit for bit.
void System::build_contacts() {
    // The margin of this build: contact_margin, or 8 dt speed_bound for fast spheres, so
    // that the list lasts about 3.5 steps however fast they are (a margin of 2 dt
    // speed_bound would last one step, and a vibrated layer would rebuild it every step).
    build_contacts(std::max(contact_margin, 8.0 * scene_.dt * speed_bound_));
}

// The contact list from the Verlet entries and the positions in the records, with `margin`.
void System::build_contacts(double margin) {
    contact_.build(verlet_, rec_.data(), scene_.Lx, scene_.Ly, margin, friction_, scene_.max_diameter);
    const PairRecord* __restrict P = rec_.data();
    // The reference of run()'s displacement check, and how far it lies from the Verlet
    // list's (run() bounds a sphere's displacement since the Verlet build by its
    // displacement since this build plus this distance).
    double offset2 = 0.0;
    for (int i = 0; i < n_; ++i) {
        cref_[i] = Vec4{P[i].r[0], P[i].r[1], P[i].r[2], 0.0};  // without the reach pad (x y z 0, as kick_drift's r)
        const double ex = P[i].r[0] - x_ref_[i], ey = P[i].r[1] - y_ref_[i], ez = P[i].r[2] - z_ref_[i];
        offset2 = std::max(offset2, ex * ex + ey * ey + ez * ez);
    }
    contact_offset_ = std::sqrt(offset2) * (1.0 + 1e-12);
}

// Conservative. A pair at least d + skin apart at the build can only interact (overlap,
// or within the dashpot's half-step reach, see contact_law.hpp) once the two
// displacements plus that reach add up to the skin; a wall pair likewise with the
// sphere's and the plane's displacements.
bool System::lists_stale(double max_displacement) const {
    const double skin = skin_, dt = scene_.dt;
    if (2.0 * max_displacement + dt * speed_bound_ >= skin) return true;
    const double bottom = std::abs(planes_.bottom_z - bottom_z_ref_);
    const double tx = planes_.top_x - top_x_ref_, tz = planes_.top_z - top_z_ref_;
    const double top = std::sqrt(tx * tx + tz * tz);
    return max_displacement + std::max(bottom, top) + 0.5 * dt * (speed_bound_ + planes_.speed(scene_, planes_.top_vz_predicted)) >= skin;
}

}  // namespace vibroshear
