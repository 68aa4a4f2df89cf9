#include "engine/system.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <limits>
#include <unordered_map>

#include "engine/random.hpp"

#include "engine/simd.hpp"

namespace vibroshear {

std::string Health::problem(const Scene& s) const {
    std::ostringstream os;
    if (!finite) os << "non-finite positions, velocities or forces";
    else if (escaped > 0) os << escaped << " sphere(s) through a plane";
    else if (!(H > 0)) os << "the planes crossed (H = " << H << " d)";
    else if (max_overlap > s.max_overlap)
        os << "overlap " << max_overlap << " d beyond the bound " << s.max_overlap << " d";
    return os.str();
}

System::System(const Scene& scene)
    : scene_(scene), lattice_(scene.params.wall_nx, scene.params.wall_ny),
      pair_law_{scene.k_n, scene.c_pp, scene.dt}, wall_law_{scene.k_n, scene.c_pw, scene.dt},
      hertz_(scene.params.contact_law == ContactLaw::hertz), pair_hertz_{scene.k_n, scene.c_pp, scene.dt},
      wall_hertz_{scene.k_n, scene.c_pw, scene.dt}, n_(scene.params.particles), friction_(scene.params.friction > 0.0), pair_tangential_{scene.k_t, scene.ct_pp, scene.params.friction, scene.dt},
      wall_tangential_{scene.k_t, scene.ct_pw, scene.params.friction, scene.dt}, dispersed_(scene.params.dispersity > 0.0) {
    top_z_ = scene_.initial_height;
    place_at_random();
    start();
}

System::System(const Scene& scene, ParticleState initial, double top_z, bool top_fixed)
    : scene_(scene), lattice_(scene.params.wall_nx, scene.params.wall_ny),
      pair_law_{scene.k_n, scene.c_pp, scene.dt}, wall_law_{scene.k_n, scene.c_pw, scene.dt},
      hertz_(scene.params.contact_law == ContactLaw::hertz), pair_hertz_{scene.k_n, scene.c_pp, scene.dt},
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
    top_z_ = top_z;
    start();
}

// What both constructors do once the spheres are placed: planes at t = 0, lists, F(0).
void System::start() {
    for (int w = 0; w < lattice_.size(); ++w) {
        const WallSite s = lattice_.site(w % lattice_.nx(), w / lattice_.nx(), 0.0);
        wall_x_.push_back(s.x);
        wall_y_.push_back(s.y);
    }
    update_planes();
    reset_dashpot_velocities();
    if (friction_) {
        tag_.resize(n_);
        for (int i = 0; i < n_; ++i) tag_[i] = i;
        spin_.assign(n_ + 2 * lattice_.size(), Spin{});
    }
    top_vz_predicted_ = top_vz_;
    update_speed_bound();
    rebuild_neighbours();
    compute_forces_now<false>();
    unpack_state();
}

template <bool Started>
double System::compute_forces_now() {
    const bool gravity = scene_.params.gravity > 0;
    auto with = [&]<class Law, bool D>() {
        if (friction_)
            return gravity ? compute_forces<true, Started, false, true, Law, D>() : compute_forces<false, Started, false, true, Law, D>();
        return gravity ? compute_forces<true, Started, false, false, Law, D>() : compute_forces<false, Started, false, false, Law, D>();
    };
    if (dispersed_)
        return hertz_ ? with.template operator()<HertzSpringDashpot, true>() : with.template operator()<LinearSpringDashpot, true>();
    return hertz_ ? with.template operator()<HertzSpringDashpot, false>() : with.template operator()<LinearSpringDashpot, false>();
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

// Random sequential placement without overlap, centres 1 d away from both planes (with
// size dispersity: at least 1 d and out of contact with the wall spheres). With size
// dispersity the diameters are drawn first, uniform in [1 - w/2, 1 + w/2], from the same
// generator, and the spheres placed largest first.
void System::place_at_random() {
    Random rng(scene_.params.seed);
    const double Lx = scene_.Lx, Ly = scene_.Ly, widest = scene_.max_diameter;
    x_.clear(); y_.clear(); z_.clear();
    if (dispersed_) {
        diameter_.resize(n_);
        for (double& d : diameter_) d = rng.uniform(scene_.min_diameter, scene_.max_diameter);
        // Largest first: random sequential placement jams later that way (the small ones
        // fill the gaps the large ones leave).
        std::sort(diameter_.begin(), diameter_.end(), std::greater<>());
    }
    // Hash grid of cells at least the widest sphere across for the overlap test.
    const int gx = static_cast<int>(Lx / widest), gy = static_cast<int>(Ly / widest);
    auto key = [&](int cx, int cy, int cz) {
        return (static_cast<std::int64_t>(cz) * gy + ((cy % gy) + gy) % gy) * gx + ((cx % gx) + gx) % gx;
    };
    std::unordered_map<std::int64_t, std::vector<int>> grid;
    const double cell_x = Lx / gx, cell_y = Ly / gy;
    const std::int64_t max_tries = 1000LL * n_ + 100000;
    std::int64_t tries = 0;
    while (static_cast<int>(x_.size()) < n_) {
        if (++tries > max_tries) {
            std::ostringstream os;
            os << "particles = " << n_ << ": could place only " << x_.size()
               << " without overlap in the initial height " << top_z_ << " d";
            throw std::invalid_argument(os.str());
        }
        const int k = static_cast<int>(x_.size());
        const double dk = dispersed_ ? diameter_[k] : 1.0;
        const double clear = dispersed_ ? std::max(1.0, 0.5 * (1.0 + dk)) : 1.0;
        const double px = rng.uniform(0.0, Lx), py = rng.uniform(0.0, Ly), pz = rng.uniform(clear, top_z_ - clear);
        const int cx = std::min(static_cast<int>(px / cell_x), gx - 1);
        const int cy = std::min(static_cast<int>(py / cell_y), gy - 1);
        const int cz = static_cast<int>(pz / widest);
        bool free = true;
        for (int dz = -1; dz <= 1 && free; ++dz)
            for (int dy = -1; dy <= 1 && free; ++dy)
                for (int dx = -1; dx <= 1 && free; ++dx) {
                    auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
                    if (it == grid.end()) continue;
                    for (int j : it->second) {
                        double rx = px - x_[j], ry = py - y_[j];
                        rx -= Lx * std::round(rx / Lx);
                        ry -= Ly * std::round(ry / Ly);
                        const double rz = pz - z_[j];
                        const double contact = dispersed_ ? 0.5 * (dk + diameter_[j]) : 1.0;
                        if (rx * rx + ry * ry + rz * rz < contact * contact) { free = false; break; }
                    }
                }
        if (!free) continue;
        grid[key(cx, cy, cz)].push_back(static_cast<int>(x_.size()));
        x_.push_back(px); y_.push_back(py); z_.push_back(pz);
    }
    vx_.assign(n_, 0.0); vy_.assign(n_, 0.0); vz_.assign(n_, 0.0);
    fx_.assign(n_, 0.0); fy_.assign(n_, 0.0); fz_.assign(n_, 0.0);
}

// Prescribed motion of the vibrating plane and the shearing plane's x, at time t.
void System::update_planes() {
    const double t = time(), a = scene_.params.amplitude, w = scene_.omega;
    if (w > 0.0) {
        bottom_z_ = a * std::sin(w * t);
        bottom_vz_ = a * w * std::cos(w * t);
    }
    top_x_ = scene_.params.shear_speed * t - top_wrap_;
}

double System::max_speed() const {
    double m = 0.0;
    for (int i = 0; i < n_; ++i) m = std::max(m, vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i]);
    return std::sqrt(m);
}

void System::update_speed_bound() { speed_bound_ = max_speed(); }

double System::plane_speed(double top_vz) const {
    return std::max(std::abs(bottom_vz_), std::hypot(scene_.params.shear_speed, top_vz));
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
// with every drift, place_walls the wall records'.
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

// Verlet entry e's key (see ContactHistory) from its spheres' tags; swapped: its ends
// are (b, a), so its xi is minus the keyed one.
std::uint64_t System::entry_key(std::size_t e, bool& swapped) const {
    const std::size_t pairs = verlet_.pairs();
    swapped = false;
    if (e < pairs) {
        const auto a = static_cast<std::uint64_t>(tag_[verlet_.pair_i[e] / 32u]);
        const auto b = static_cast<std::uint64_t>(tag_[verlet_.pair_j[e] / 32u]);
        swapped = b < a;
        return swapped ? (b << 32 | a) : (a << 32 | b);
    }
    const auto a = static_cast<std::uint64_t>(tag_[verlet_.wall_i[e - pairs] / 32u]);
    const auto record = static_cast<std::uint64_t>(verlet_.wall_j[e - pairs] / 32u) - static_cast<std::uint64_t>(n_);
    return a << 32 | (std::uint64_t{1} << 31) | record;
}

HistoryMap System::history_by_key() const {
    HistoryMap out;
    const double live = static_cast<double>(step_) - 1.0;
    for (std::size_t e = 0; e < history_.size(); ++e) {
        if (!(history_[e][3] >= live)) continue;
        bool swapped;
        const std::uint64_t key = entry_key(e, swapped);
        Vec4 h = history_[e];
        if (swapped) h = Vec4{-h[0], -h[1], -h[2], h[3]};
        out.emplace(key, h);
    }
    return out;
}

void System::set_histories(const HistoryMap& by_key) {
    history_.assign(verlet_.size(), Vec4{0.0, 0.0, 0.0, -std::numeric_limits<double>::infinity()});
    if (by_key.empty()) return;
    for (std::size_t e = 0; e < history_.size(); ++e) {
        bool swapped;
        const Vec4* found = by_key.find(entry_key(e, swapped));
        if (!found) continue;
        const Vec4 h = *found;
        history_[e] = swapped ? Vec4{-h[0], -h[1], -h[2], h[3]} : h;
    }
}

void System::rebuild_neighbours() {
    const double Lx = scene_.Lx, Ly = scene_.Ly;
    for (int i = 0; i < n_; ++i) {
        x_[i] -= Lx * std::floor(x_[i] / Lx);
        y_[i] -= Ly * std::floor(y_[i] / Ly);
        if (x_[i] >= Lx) x_[i] -= Lx;
        if (y_[i] >= Ly) y_[i] -= Ly;
    }
    const double vt = scene_.params.shear_speed * time();
    top_wrap_ = Lx * std::floor(vt / Lx);
    top_x_ = vt - top_wrap_;
    choose_skin();
    HistoryMap histories;
    if (friction_) histories = history_by_key();
    permute(list_.sort_by_cell(x_, y_, z_, Lx, Ly, scene_.max_diameter + skin_));
    build_lists();
    if (friction_) set_histories(histories);
}

// The Verlet skin of the next build: the scene's, or wider where spheres or planes are
// fast enough to use it up in fewer than about 15 steps (a vibrated gas: at 40 V the
// scene's 0.2 d lasted 4 steps and the builds took half the time), at most 1 d and what
// leaves three cells across the box. Only which far pairs are listed depends on it, not
// a force. A checkpoint keeps the skin in use with the lists' references.
void System::choose_skin() {
    const double fast = 30.0 * scene_.dt * std::max(max_speed(), plane_speed(top_vz_));
    const double widest =
        std::min({1.0, 0.99 * scene_.Lx / 3.0 - scene_.max_diameter, 0.99 * scene_.Ly / 3.0 - scene_.max_diameter});
    skin_ = std::max(scene_.params.skin, std::min(fast, widest));
}

void System::build_lists() {
    x_ref_ = x_; y_ref_ = y_; z_ref_ = z_;
    bottom_z_ref_ = bottom_z_;
    top_z_ref_ = top_z_;
    top_x_ref_ = top_x_;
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
    // (see place_walls), with the shift that selects the image found.
    // (The largest contact distance against a wall sphere: (d_max + d)/2, d without dispersity.)
    const double rc = 0.5 * (scene_.max_diameter + 1.0) + skin_, rc2 = rc * rc, Lx = scene_.Lx, Ly = scene_.Ly;
    const double bottom_z = bottom_z_ref_, top_z = top_z_ref_, top_x = top_x_ref_;
    for (WallPairs* w : {&bottom_, &top_}) {
        w->particle.clear(); w->x.clear(); w->y.clear();
    }
    verlet_.clear_walls();
    const int nw = lattice_.size();
    std::uint32_t oi = 0;
    auto add_entry = [&](const WallSite& s, int record, double record_x) {
        verlet_.add_wall(oi, static_cast<std::uint32_t>(record) * 32u,
                         static_cast<std::int8_t>(-std::lround((s.x - record_x) / Lx)),
                         static_cast<std::int8_t>(-std::lround((s.y - wall_y_[s.index]) / Ly)));
    };
    for (int i = 0; i < n_; ++i) {
        oi = static_cast<std::uint32_t>(i) * 32u;
        const double db = z_ref_[i] - bottom_z, dt = top_z - z_ref_[i];
        if (std::abs(db) < rc) {
            sites_.clear();
            lattice_.sites_within(x_ref_[i], y_ref_[i], 0.0, std::sqrt(rc2 - db * db), sites_);
            for (const WallSite& s : sites_) {
                bottom_.particle.push_back(i); bottom_.x.push_back(s.x); bottom_.y.push_back(s.y);
                add_entry(s, n_ + s.index, wall_x_[s.index]);
            }
        }
        if (std::abs(dt) < rc) {
            sites_.clear();
            lattice_.sites_within(x_ref_[i], y_ref_[i], top_x, std::sqrt(rc2 - dt * dt), sites_);
            for (const WallSite& s : sites_) {
                top_.particle.push_back(i); top_.x.push_back(s.x - top_x); top_.y.push_back(s.y);
                add_entry(s, n_ + nw + s.index, wall_x_[s.index] + top_x);
            }
        }
    }
    // The half list in the flat form of the contact list, which build_contacts filters.
    verlet_.set_pairs(list_, n_);
}

// The wall spheres' records at the current step: position and velocity of their plane
// (the shearing plane's predicted velocity, as the flowing spheres' dashpot velocities).
void System::place_walls() {
    const int nw = lattice_.size();
    PairRecord* __restrict bottom = rec_.data() + n_;
    PairRecord* __restrict top = bottom + nw;
    const Vec4 ub = {0.0, 0.0, bottom_vz_, 0.0}, ut = {scene_.params.shear_speed, 0.0, top_vz_predicted_, 0.0};
    const double pad_b = reach_pad(&ub[0], scene_.dt), pad_t = reach_pad(&ut[0], scene_.dt);
    for (int w = 0; w < nw; ++w) {
        bottom[w].r = Vec4{wall_x_[w], wall_y_[w], bottom_z_, pad_b};
        bottom[w].u = ub;
        top[w].r = Vec4{wall_x_[w] + top_x_, wall_y_[w], top_z_, pad_t};
        top[w].u = ut;
    }
    if (friction_) {
        // The planes' velocities over the last drift (the tangential springs' stretch).
        const double t = time() - 0.5 * scene_.dt, a = scene_.params.amplitude, om = scene_.omega;
        const Vec4 vb = {0.0, 0.0, om > 0.0 ? a * om * std::cos(om * t) : 0.0, 0.0};
        const Vec4 vt = {scene_.params.shear_speed, 0.0, top_vz_, 0.0};
        for (int w = 0; w < nw; ++w) {
            vel_[n_ + w] = vb;
            vel_[n_ + nw + w] = vt;
        }
    }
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
    // that the list lasts about 3.5 steps however fast they are (with 2 dt speed_bound,
    // valid for one step, a vibrated layer rebuilt it every step: 20 -> 15 ns per
    // particle-step at f = 1, A = 1).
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
    const double bottom = std::abs(bottom_z_ - bottom_z_ref_);
    const double tx = top_x_ - top_x_ref_, tz = top_z_ - top_z_ref_;
    const double top = std::sqrt(tx * tx + tz * tz);
    return max_displacement + std::max(bottom, top) + 0.5 * dt * (speed_bound_ + plane_speed(top_vz_predicted_)) >= skin;
}

template <bool Gravity, bool Started, bool Energy, bool Friction, class Law, bool Dispersed>
double System::compute_forces() {
    const int n = n_;
    const auto F = force_slots<Friction>();
    ForceTorque* __restrict FT = force_torque_.data();
    const int nw = lattice_.size();
    const double weight = Gravity ? -scene_.mass * scene_.params.gravity : 0.0;
    if constexpr (!Started) {
        if constexpr (Dispersed)
            for (int i = 0; i < n; ++i) F(i) = Vec4{0.0, 0.0, Gravity ? -mass_[i] * scene_.params.gravity : 0.0, 0.0};
        else
            for (int i = 0; i < n; ++i) F(i) = Vec4{0.0, 0.0, weight, 0.0};
    }
    for (int w = n; w < n + 2 * nw; ++w) F(w) = Vec4{0.0, 0.0, 0.0, 0.0};
    if constexpr (Friction) {
        // The flowing spheres' torque slots were reset by spin_kick (Started).
        for (int w = Started ? n : 0; w < n + 2 * nw; ++w) FT[w].t = Vec4{0.0, 0.0, 0.0, 0.0};
    }
    place_walls();
    const double Lx = scene_.Lx, Ly = scene_.Ly;
    // Every entry of the contact list in two segments (engine/pair_loop.hpp), the pairs
    // of flowing spheres [0, wall_begin) and the wall entries after them, each with its
    // law (a wall sphere is infinitely heavy: the dashpot of m_eff = m, not m/2).
    double dissipated = 0.0;  // by the dashpots over the step (Energy only)
    // The half-step reach of a force (contact_law.hpp: |h| = dt |v_n| / 2): between two
    // flowing spheres |v_n| <= 2 max|u|, against a wall sphere max|u| + its plane's speed.
    // For the scalar loops (dispersity, friction without AVX-512); the AVX-512 reach pass
    // bounds each entry by its own two records' reach pads instead.
    const double pair_reach = 1.0 + scene_.dt * speed_bound_;
    const double wall_reach = 1.0 + 0.5 * scene_.dt * (speed_bound_ + plane_speed(top_vz_predicted_));
    double max_overlap = 0.0;
    const auto [pair_law, wall_law] = laws<Law>();
    if constexpr (Friction) {
        auto segment = [&](const Law law, const TangentialSpring tangential, double reach, std::size_t begin,
                           std::size_t end) {
            if constexpr (Dispersed) {
                return frictional_segment<Energy, Law, true>(law, tangential, contact_, begin, end, reach, rec_.data(),
                                                             spin_.data(), vel_.data(), force_torque_.data(),
                                                             history_.data(), static_cast<double>(step_),
                                                             Lx, Ly, dissipated, sizes_);
            } else {
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
                return frictional_segment_avx512<Energy>(law, tangential, contact_, begin, end, rec_.data(),
                                                         spin_.data(), vel_.data(), force_torque_.data(),
                                                         history_.data(), static_cast<double>(step_), Lx,
                                                         Ly, friction_buffers_, dissipated);
#else
                return frictional_segment<Energy>(law, tangential, contact_, begin, end, reach, rec_.data(), spin_.data(),
                                                  vel_.data(), force_torque_.data(),
                                                  history_.data(), static_cast<double>(step_), Lx, Ly, dissipated);
#endif
            }
        };
        const double pairs = segment(pair_law, pair_tangential_, pair_reach, 0, contact_.wall_begin);
        max_overlap = std::max(pairs, segment(wall_law, wall_tangential_, wall_reach, contact_.wall_begin, contact_.size));
    } else {
        auto segment = [&](const Law law, double reach, std::size_t begin, std::size_t end) {
            if constexpr (Dispersed)
                return dispersed_segment<Energy>(law, sizes_, contact_, begin, end, reach, rec_.data(), force_.data(), Lx, Ly,
                                                 dissipated);
            else
                return pair_segment<Energy>(law, contact_, begin, end, rec_.data(), force_.data(), buffers_, Lx, Ly, dissipated);
        };
        max_overlap = std::max(segment(pair_law, pair_reach, 0, contact_.wall_begin),
                               segment(wall_law, wall_reach, contact_.wall_begin, contact_.size));
    }

    // The grains' forces on the planes: the sums over their wall spheres' slots.
    Vec4 bottom = {0.0, 0.0, 0.0, 0.0}, top = {0.0, 0.0, 0.0, 0.0};
    for (int w = 0; w < nw; ++w) {
        bottom += F(n + w);
        top += F(n + nw + w);
    }
    Fz_bottom_ = bottom[2];
    Fx_top_ = top[0];
    Fz_top_ = top[2];
    max_overlap_ = max_overlap;
    return dissipated;
}

// Velocity Verlet. The second half kick of one step and the first of the next use the
// same force and follow each other, so they run in one pass over the spheres together
// with the drift (Kicks = 2; Kicks = 1 starts a run). With the drift come the dashpot
// velocity, the predicted full-step velocity v(t + dt) ~ v(t + dt/2) + dt/2 F(t)/m, and
// the two maxima the list checks need (returned: squared displacement since the
// contact list's build, squared dashpot speed). Spins (friction): also the spins' half
// kicks, the predicted spins and the torques' reset, as spin_kick (in the same pass:
// a pass of its own was 5 % of the frictional step).
template <int Kicks, bool Gravity, bool Dispersed, bool Spins>
System::Drift System::kick_drift() {
    const double dt = scene_.dt, h = 0.5 * dt / scene_.mass;
    [[maybe_unused]] const double h_spin = Spins ? 0.5 * scene_.dt / scene_.inertia : 0.0;
    // The force slots, once read, start the next force sum (the weight, or zero).
    const Vec4 start = {0.0, 0.0, Gravity ? -scene_.mass * scene_.params.gravity : 0.0, 0.0};
    PairRecord* __restrict rec = rec_.data();
    Vec4* __restrict vel = vel_.data();
    const auto F = force_slots<Spins>();
    const Vec4* __restrict ref = cref_.data();
    // One sphere: returns its squared displacement since the contact list's build and
    // its squared dashpot speed, as x y z 0 vectors of squares. Its position is stored
    // as x y z 0; the caller writes the reach pad.
    // (With dispersity each sphere's own dt/(2 m_i) and weight.)
    auto sphere = [&](int i, Vec4& e2, Vec4& u2) __attribute__((always_inline)) {
        const Vec4 f = F(i);
        double hi = h;
        if constexpr (Dispersed) {
            hi = half_kick_[i];
            F(i) = Vec4{0.0, 0.0, Gravity ? -mass_[i] * scene_.params.gravity : 0.0, 0.0};
        } else {
            F(i) = start;
        }
        Vec4 v = vel[i] + hi * f;
        if constexpr (Kicks == 2) v += hi * f;
        const Vec4 u = v + hi * f;
        Vec4 r = rec[i].r + dt * v;
        // x y z 0 for the displacement (the caller writes the reach pad).
#if defined(__AVX2__)
        r = _mm256_blend_pd(r, _mm256_setzero_pd(), 0x8);  // (r[3] = 0 compiles to three shuffles)
#else
        r[3] = 0.0;
#endif
        vel[i] = v;
        rec[i].r = r;
        rec[i].u = u;
        const Vec4 e = r - ref[i];
        e2 = e * e;
        u2 = u * u;
        if constexpr (Spins) spin_kick_one<Kicks, Dispersed>(i, h_spin);
    };
    double max_c2 = 0.0, max_u2 = 0.0;
    int i = 0;
#if defined(__AVX2__)
    // Four spheres at a time, so that the sums of squares are added across in a few
    // shuffles (the pad lanes are zero: x^2 + y^2 + (z^2 + 0) as one sphere alone).
    auto sums4 = [](Vec4 a, Vec4 b, Vec4 c, Vec4 d) __attribute__((always_inline)) {
        const __m256d ab = _mm256_hadd_pd(a, b), cd = _mm256_hadd_pd(c, d);  // a0+a1 b0+b1 a2+a3 b2+b3 ...
        return _mm256_add_pd(_mm256_permute2f128_pd(ab, cd, 0x20), _mm256_permute2f128_pd(ab, cd, 0x31));
    };
    __m256d mc = _mm256_setzero_pd(), mu = _mm256_setzero_pd();
    for (; i + 4 <= n_; i += 4) {
        Vec4 e0, e1, e2, e3, u0, u1, u2, u3;
        sphere(i, e0, u0);
        sphere(i + 1, e1, u1);
        sphere(i + 2, e2, u2);
        sphere(i + 3, e3, u3);
        mc = _mm256_max_pd(mc, sums4(e0, e1, e2, e3));
        const __m256d speed2 = sums4(u0, u1, u2, u3);
        mu = _mm256_max_pd(mu, speed2);
#if defined(__AVX512F__) && defined(__AVX512VL__)
        // The four reach pads (read by the AVX-512 reach pass only), dt |u| / 2 from an
        // estimate of 1/|u| good to 2^-14, made an upper bound by 2^-12 more: a bound is
        // all the pass needs (a NaN or infinite speed gives a NaN pad: its entries are kept).
        const __m256d floor = _mm256_set1_pd(std::numeric_limits<double>::min());
        const __m256d speed = _mm256_mul_pd(speed2, _mm256_rsqrt14_pd(_mm256_max_pd(speed2, floor)));
        const __m256d pads = _mm256_mul_pd(_mm256_set1_pd(0.5 * dt * (1.0 + 0x1p-12)), speed);
        // Into the positions' fourth lanes, by stores of 64-bit halves (one shuffle).
        const __m128d low = _mm256_castpd256_pd128(pads), high = _mm256_extractf128_pd(pads, 1);
        _mm_storel_pd(&rec[i].r[3], low);
        _mm_storeh_pd(&rec[i + 1].r[3], low);
        _mm_storel_pd(&rec[i + 2].r[3], high);
        _mm_storeh_pd(&rec[i + 3].r[3], high);
#endif
    }
    alignas(32) double lanes[8];
    _mm256_store_pd(lanes, mc);
    _mm256_store_pd(lanes + 4, mu);
    for (int q = 0; q < 4; ++q) {
        max_c2 = std::max(max_c2, lanes[q]);
        max_u2 = std::max(max_u2, lanes[4 + q]);
    }
#endif
    for (; i < n_; ++i) {
        Vec4 e2, u2;
        sphere(i, e2, u2);
        max_c2 = std::max(max_c2, (e2[0] + e2[1]) + e2[2]);
        max_u2 = std::max(max_u2, (u2[0] + u2[1]) + u2[2]);
        rec[i].r[3] = reach_pad(&rec[i].u[0], dt);
    }
    return {max_c2, max_u2};
}

template <bool Dispersed>
void System::kick() {
    const double h = 0.5 * scene_.dt / scene_.mass;
    Vec4* __restrict vel = vel_.data();
    if constexpr (Dispersed)
        for (int i = 0; i < n_; ++i) vel[i] += half_kick_[i] * force_of(i);
    else
        for (int i = 0; i < n_; ++i) vel[i] += h * force_of(i);
}

// The shearing plane's half kicks and drift, with every rounding written out (no
// contraction into FMAs left to the compiler): inlined, the compiler's choice of which
// products it fused followed the code around them, so that a run keeping the energy
// account drifted from one without it in the last bits. Written as the compiler had
// compiled them before (so runs are bit for bit those of before): fused, but without
// fusing the first half kick and the drift under gravity.
template <bool Gravity>
[[gnu::optimize("fp-contract=off")]] void System::plane_kick_drift(double half_inv_M, double plane_weight) {
    if constexpr (Gravity) {
        const double kick = half_inv_M * ((Fz_top_ - scene_.load) - plane_weight);
        top_vz_ += kick;
        top_vz_predicted_ = top_vz_ + kick;
        top_z_ += scene_.dt * top_vz_;
    } else {
        const double force = Fz_top_ - scene_.load;
        top_vz_ = std::fma(half_inv_M, force, top_vz_);
        top_vz_predicted_ = std::fma(half_inv_M, force, top_vz_);
        top_z_ = std::fma(scene_.dt, top_vz_, top_z_);
    }
}

template <bool Gravity>
[[gnu::optimize("fp-contract=off")]] void System::plane_kick(double half_inv_M, double plane_weight) {
    const double force = Gravity ? (Fz_top_ - scene_.load) - plane_weight : Fz_top_ - scene_.load;
    top_vz_ = std::fma(half_inv_M, force, top_vz_);
}

template <int Kicks, bool Dispersed>
void System::spin_kick_one(int i, double h0) {
    Spin* __restrict spin = spin_.data();
    ForceTorque* __restrict ft = force_torque_.data();
    const Vec4 t = ft[i].t;
    double h = h0;
    if constexpr (Dispersed) h = half_spin_kick_[i];
    Vec4 w = spin[i].drift + h * t;
    if constexpr (Kicks == 0) {
        spin[i].drift = w;  // the last half kick of a run: the torque stays for the next run's first
        return;
    }
    if constexpr (Kicks == 2) w += h * t;
    spin[i].drift = w;
    spin[i].predicted = w + h * t;
    ft[i].t = Vec4{0.0, 0.0, 0.0, 0.0};
}

template <int Kicks, bool Dispersed>
void System::spin_kick() {
    const double h0 = 0.5 * scene_.dt / scene_.inertia;
    for (int i = 0; i < n_; ++i) spin_kick_one<Kicks, Dispersed>(i, h0);
}

template <bool Gravity, bool Energy, bool Friction, class Law, bool Dispersed>
void System::run(std::int64_t steps, StepSums& sums) {
    if (steps <= 0) return;
    const double dt = scene_.dt;
    const double plane_weight = Gravity ? scene_.plane_mass * scene_.params.gravity : 0.0;
    const double half_inv_M = 0.5 * dt / scene_.plane_mass;
    // The energy account (EnergyAccount): each step's works from the forces at its two
    // ends; gravity's from the displacement of the centre of mass over the whole run.
    EnergyAccount acc;
    double sum_z_before = 0.0, top_z_before = 0.0;
    double Fz_bottom_before = 0.0, Fx_top_before = 0.0, bottom_z_before = 0.0, top_z_step = 0.0;
    if constexpr (Energy) {
        if constexpr (Gravity)
            for (int i = 0; i < n_; ++i) sum_z_before += Dispersed ? mass_[i] * z_[i] : z_[i];
        top_z_before = top_z_;
        Fz_bottom_before = Fz_bottom_;
        Fx_top_before = Fx_top_;
        bottom_z_before = bottom_z_;
        top_z_step = top_z_;
    }
    Drift drift = kick_drift<1, Gravity, Dispersed, Friction>();
    for (std::int64_t s = 0; s < steps; ++s) {
        // The particles have been kicked and drifted to t + dt; now the planes.
        if (!top_fixed_) plane_kick_drift<Gravity>(half_inv_M, plane_weight);
        ++step_;
        update_planes();
        speed_bound_ = std::sqrt(drift.max_u2);
        // A sphere's displacement since the Verlet build is at most its displacement since
        // the contact list's build plus the distance between the two references.
        const double moved = std::sqrt(drift.max_c2);
        if (lists_stale(moved + contact_offset_)) {
            unpack_state();
            rebuild_neighbours();  // and the contact list
        } else if (2.0 * moved + dt * speed_bound_ >= contact_.margin) {
            build_contacts();
        }
        const double dissipated = compute_forces<Gravity, true, Energy, Friction, Law, Dispersed>();
        if (!top_fixed_) plane_kick<Gravity>(half_inv_M, plane_weight);

        sums.steps += 1;
        sums.H += top_z_ - bottom_z_;
        sums.Fx_top += Fx_top_;
        sums.Fz_top += Fz_top_;
        sums.Fz_bottom += Fz_bottom_;
        sums.power += -Fz_bottom_ * bottom_vz_;
        sums.max_overlap = std::max(sums.max_overlap, max_overlap_);
        if constexpr (Energy) {
            acc.steps += 1;
            acc.dissipated += dissipated;
            acc.work_bottom -= 0.5 * (Fz_bottom_before + Fz_bottom_) * (bottom_z_ - bottom_z_before);
            acc.work_shear -= 0.5 * (Fx_top_before + Fx_top_) * (scene_.params.shear_speed * dt);
            acc.work_load -= scene_.load * (top_z_ - top_z_step);
            Fz_bottom_before = Fz_bottom_;
            Fx_top_before = Fx_top_;
            bottom_z_before = bottom_z_;
            top_z_step = top_z_;
        } else {
            (void)dissipated;
        }
        if (s + 1 < steps) {
            drift = kick_drift<2, Gravity, Dispersed, Friction>();  // the end of this step and the start of the next
        } else {
            kick<Dispersed>();
            if constexpr (Friction) spin_kick<0, Dispersed>();
        }
    }
    unpack_state();
    if constexpr (Energy) {
        if constexpr (Gravity) {
            double sum_z = 0.0;
            for (int i = 0; i < n_; ++i) sum_z += Dispersed ? mass_[i] * z_[i] : z_[i];
            // (With dispersity the sums are of m_i z_i, the mass already in them.)
            acc.work_gravity = -(Dispersed ? 1.0 : scene_.mass) * scene_.params.gravity * (sum_z - sum_z_before) -
                               plane_weight * (top_z_ - top_z_before);
        }
        energy_.steps += acc.steps;
        energy_.dissipated += acc.dissipated;
        energy_.work_bottom += acc.work_bottom;
        energy_.work_shear += acc.work_shear;
        energy_.work_load += acc.work_load;
        energy_.work_gravity += acc.work_gravity;
    }
}

void System::advance(std::int64_t steps, StepSums& sums) {
    // The effects a scene calls for are chosen here, once, not per contact.
    const bool gravity = scene_.params.gravity > 0.0;
    auto with_sizes = [&]<bool Energy, bool Friction, class Law>() {
        if (dispersed_) {
            if (gravity) run<true, Energy, Friction, Law, true>(steps, sums);
            else run<false, Energy, Friction, Law, true>(steps, sums);
        } else {
            if (gravity) run<true, Energy, Friction, Law, false>(steps, sums);
            else run<false, Energy, Friction, Law, false>(steps, sums);
        }
    };
    auto with_law = [&]<bool Energy, bool Friction>() {
        if (hertz_) with_sizes.template operator()<Energy, Friction, HertzSpringDashpot>();
        else with_sizes.template operator()<Energy, Friction, LinearSpringDashpot>();
    };
    if (friction_) {
        if (energy_on_) with_law.template operator()<true, true>();
        else with_law.template operator()<false, true>();
    } else {
        if (energy_on_) with_law.template operator()<true, false>();
        else with_law.template operator()<false, false>();
    }
}

void System::advance(std::int64_t steps) {
    StepSums sums;
    advance(steps, sums);
}

void System::start_energy_account() {
    energy_on_ = true;
    energy_ = {};
    energy_.kinetic_start = kinetic_energy() + plane_kinetic_energy();
    if (friction_) energy_.kinetic_start += rotational_energy();
    energy_.elastic_start = elastic_energy();
}

EnergyAccount System::energy_account() const {
    EnergyAccount e = energy_;
    e.kinetic_end = kinetic_energy() + plane_kinetic_energy();
    if (friction_) e.kinetic_end += rotational_energy();
    e.elastic_end = elastic_energy();
    return e;
}

SystemState System::save() const {
    SystemState s;
    s.step = step_;
    s.x = x_; s.y = y_; s.z = z_; s.vx = vx_; s.vy = vy_; s.vz = vz_; s.fx = fx_; s.fy = fy_; s.fz = fz_;
    s.top_z = top_z_; s.top_vz = top_vz_;
    s.Fx_top = Fx_top_; s.Fz_top = Fz_top_; s.Fz_bottom = Fz_bottom_;
    s.rebuilds = rebuilds_;
    s.lists = true;
    s.skin = skin_;
    s.top_wrap = top_wrap_;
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

// The live histories: those updated at this step (a system between runs: its last
// force evaluation was at this step).
std::vector<System::ContactHistory> System::histories() const {
    std::vector<ContactHistory> out;
    if (!friction_) return out;
    for (const auto& [key, h] : history_by_key())
        if (h[3] == static_cast<double>(step_)) out.push_back({key, h[0], h[1], h[2]});
    std::sort(out.begin(), out.end(), [](const ContactHistory& a, const ContactHistory& b) { return a.key < b.key; });
    return out;
}

Eigen::Vector3d System::spin(int i) const {
    if (!friction_) return Eigen::Vector3d::Zero();
    return {spin_[i].drift[0], spin_[i].drift[1], spin_[i].drift[2]};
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
    top_z_ = s.top_z;
    top_vz_ = s.top_vz;
    top_vz_predicted_ = top_vz_;
    Fx_top_ = s.Fx_top; Fz_top_ = s.Fz_top; Fz_bottom_ = s.Fz_bottom;
    energy_on_ = s.energy_on;
    energy_ = s.energy;
    if (!s.lists) {
        // A state saved right after a rebuild (the former save()): its positions are
        // wrapped and in cell order already, so rebuilding gives the lists it had.
        update_planes();
        rebuild_neighbours();
        rebuilds_ = s.rebuilds;
        return;
    }
    top_wrap_ = s.top_wrap;
    update_planes();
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

double System::kinetic_energy() const {
    double sum = 0.0;
    if (dispersed_) {
        for (int i = 0; i < n_; ++i) sum += mass_[i] * (vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i]);
        return 0.5 * sum;
    }
    for (int i = 0; i < n_; ++i) sum += vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i];
    return 0.5 * scene_.mass * sum;
}

double System::rotational_energy() const {
    double spins = 0.0;
    if (dispersed_ && !spin_.empty()) {
        for (int i = 0; i < n_; ++i) {
            const Vec4& w = spin_[i].drift;
            spins += mass_[i] * diameter_[i] * diameter_[i] / 10.0 * ((w[0] * w[0] + w[1] * w[1]) + w[2] * w[2]);
        }
        return 0.5 * spins;
    }
    for (const Spin& s : std::span(spin_).first(spin_.empty() ? 0 : n_))
        spins += (s.drift[0] * s.drift[0] + s.drift[1] * s.drift[1]) + s.drift[2] * s.drift[2];
    return 0.5 * scene_.inertia * spins;
}

double System::plane_kinetic_energy() const { return 0.5 * scene_.plane_mass * top_vz_ * top_vz_; }

// Elastic energy of the normal contacts with the scene's law (a template, so that each
// law's sum is the loop it always was), then of the tangential springs.
template <class Law>
double System::normal_elastic_energy() const {
    const auto [pair_law, wall_law] = laws<Law>();
    double e = 0.0;
    const auto& first = list_.first();
    for (int i = 0; i < n_; ++i)
        for (int k = first[i]; k < first[i + 1]; ++k) {
            const int j = list_.partner()[k];
            const double dx = x_[i] - x_[j] + list_.shift_x()[k] * scene_.Lx;
            const double dy = y_[i] - y_[j] + list_.shift_y()[k] * scene_.Ly;
            const double dz = z_[i] - z_[j];
            const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
            if (dispersed_) {
                const double contact = 0.5 * (diameter_[i] + diameter_[j]);
                if (r < contact) e += pair_law.elastic_energy(contact - r);
            } else if (r < 1.0) {
                e += pair_law.elastic_energy(1.0 - r);
            }
        }
    auto walls = [&](const WallPairs& w, double wx0, double wz) {
        for (std::size_t k = 0; k < w.particle.size(); ++k) {
            const int i = w.particle[k];
            const double dx = x_[i] - (w.x[k] + wx0), dy = y_[i] - w.y[k], dz = z_[i] - wz;
            const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
            if (dispersed_) {
                const double contact = 0.5 * (diameter_[i] + 1.0);
                if (r < contact) e += wall_law.elastic_energy(contact - r);
            } else if (r < 1.0) {
                e += wall_law.elastic_energy(1.0 - r);
            }
        }
    };
    walls(bottom_, 0.0, bottom_z_);
    walls(top_, top_x_, top_z_);
    // The tangential springs (the same k_t against flowing and wall spheres).
    for (const ContactHistory& h : histories()) e += pair_tangential_.elastic_energy({h.x, h.y, h.z});
    return e;
}

double System::elastic_energy() const {
    return hertz_ ? normal_elastic_energy<HertzSpringDashpot>() : normal_elastic_energy<LinearSpringDashpot>();
}

Eigen::Vector3d System::momentum() const {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    if (dispersed_) {
        for (int i = 0; i < n_; ++i) p += mass_[i] * Eigen::Vector3d(vx_[i], vy_[i], vz_[i]);
        return p;
    }
    for (int i = 0; i < n_; ++i) p += Eigen::Vector3d(vx_[i], vy_[i], vz_[i]);
    return scene_.mass * p;
}

Health System::health() const {
    Health h;
    h.H = top_z_ - bottom_z_;
    h.max_overlap = max_overlap_;
    h.finite = std::isfinite(top_z_) && std::isfinite(top_vz_) && std::isfinite(Fx_top_) && std::isfinite(Fz_top_);
    for (int i = 0; i < n_; ++i) {
        const double s = x_[i] + y_[i] + z_[i] + vx_[i] + vy_[i] + vz_[i] + fx_[i] + fy_[i] + fz_[i];
        if (!std::isfinite(s)) h.finite = false;
        if (z_[i] < bottom_z_ || z_[i] > top_z_) ++h.escaped;
    }
    return h;
}

std::size_t System::bytes() const {
    std::size_t b = sizeof(*this);
    for (const auto* v : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &fx_, &fy_, &fz_, &x_ref_, &y_ref_, &z_ref_, &scratch_,
                          &bottom_.x, &bottom_.y, &top_.x, &top_.y})
        b += v->capacity() * sizeof(double);
    b += rec_.capacity() * sizeof(PairRecord);
    b += (vel_.capacity() + force_.capacity() + cref_.capacity()) * sizeof(Vec4);
    b += (tag_.capacity() * sizeof(int)) + spin_.capacity() * sizeof(Spin) + history_.capacity() * sizeof(Vec4);
    b += force_torque_.capacity() * sizeof(ForceTorque);
    for (const auto* v : {&diameter_, &mass_, &half_kick_, &half_spin_kick_, &record_radius_, &record_inv_mass_})
        b += v->capacity() * sizeof(double);
    b += buffers_.bytes() + verlet_.bytes() + contact_.bytes() + (wall_x_.capacity() + wall_y_.capacity()) * sizeof(double);
    b += (bottom_.particle.capacity() + top_.particle.capacity()) * sizeof(int);
    b += (list_.first().capacity() + list_.partner().capacity()) * sizeof(int);
    b += list_.shift_x().capacity() + list_.shift_y().capacity();
    b += (static_cast<std::size_t>(list_.cells_x()) * list_.cells_y() * list_.cells_z() + 1 + 3 * n_) * sizeof(int);
    return b;
}

}  // namespace vibroshear
