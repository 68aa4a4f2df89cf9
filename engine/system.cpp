#include "engine/system.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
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
      pair_law_{scene.k_n, scene.c_pp, scene.dt}, wall_law_{scene.k_n, scene.c_pw, scene.dt}, n_(scene.params.particles) {
    top_z_ = scene_.initial_height;
    place_at_random();
    start();
}

System::System(const Scene& scene, ParticleState initial, double top_z, bool top_fixed)
    : scene_(scene), lattice_(scene.params.wall_nx, scene.params.wall_ny),
      pair_law_{scene.k_n, scene.c_pp, scene.dt}, wall_law_{scene.k_n, scene.c_pw, scene.dt},
      n_(static_cast<int>(initial.x.size())), top_fixed_(top_fixed) {
    for (auto* v : {&initial.y, &initial.z, &initial.vx, &initial.vy, &initial.vz})
        if (static_cast<int>(v->size()) != n_) throw std::invalid_argument("ParticleState: arrays of unequal length");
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
    top_vz_predicted_ = top_vz_;
    update_speed_bound();
    rebuild_neighbours();
    if (scene_.params.gravity > 0) compute_forces<true, false>();
    else compute_forces<false, false>();
    unpack_state();
}

// Random sequential placement without overlap, centres 1 d away from both planes.
void System::place_at_random() {
    Random rng(scene_.params.seed);
    const double Lx = scene_.Lx, Ly = scene_.Ly, zlo = 1.0, zhi = top_z_ - 1.0;
    x_.clear(); y_.clear(); z_.clear();
    // Hash grid of unit cells for the overlap test.
    const int gx = static_cast<int>(Lx), gy = static_cast<int>(Ly);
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
        const double px = rng.uniform(0.0, Lx), py = rng.uniform(0.0, Ly), pz = rng.uniform(zlo, zhi);
        const int cx = std::min(static_cast<int>(px / cell_x), gx - 1);
        const int cy = std::min(static_cast<int>(py / cell_y), gy - 1);
        const int cz = static_cast<int>(pz);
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
                        if (rx * rx + ry * ry + rz * rz < 1.0) { free = false; break; }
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
    rec_.resize(n_ + 2 * lattice_.size());
    vel_.resize(n_);
    force_.resize(n_ + 2 * lattice_.size());
    cref_.resize(n_);
    for (int i = 0; i < n_; ++i) {
        rec_[i].r = Vec4{x_[i], y_[i], z_[i], 0.0};
        vel_[i] = Vec4{vx_[i], vy_[i], vz_[i], 0.0};
        force_[i] = Vec4{fx_[i], fy_[i], fz_[i], 0.0};
    }
}

void System::unpack_state() {
    for (int i = 0; i < n_; ++i) {
        x_[i] = rec_[i].r[0]; y_[i] = rec_[i].r[1]; z_[i] = rec_[i].r[2];
        vx_[i] = vel_[i][0]; vy_[i] = vel_[i][1]; vz_[i] = vel_[i][2];
        fx_[i] = force_[i][0]; fy_[i] = force_[i][1]; fz_[i] = force_[i][2];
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
    permute(list_.sort_by_cell(x_, y_, z_, Lx, Ly, 1.0 + skin_));
    build_lists();
}

// The Verlet skin of the next build: the scene's, or wider where spheres or planes are
// fast enough to use it up in fewer than about 15 steps (a vibrated gas: at 40 V the
// scene's 0.2 d lasted 4 steps and the builds took half the time), at most 1 d and what
// leaves three cells across the box. Only which far pairs are listed depends on it, not
// a force. A checkpoint keeps the skin in use with the lists' references.
void System::choose_skin() {
    const double fast = 30.0 * scene_.dt * std::max(max_speed(), plane_speed(top_vz_));
    const double widest = std::min({1.0, 0.99 * scene_.Lx / 3.0 - 1.0, 0.99 * scene_.Ly / 3.0 - 1.0});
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
    const double rc = 1.0 + skin_, rc2 = rc * rc, Lx = scene_.Lx, Ly = scene_.Ly;
    const double bottom_z = bottom_z_ref_, top_z = top_z_ref_, top_x = top_x_ref_;
    for (WallPairs* w : {&bottom_, &top_}) {
        w->particle.clear(); w->x.clear(); w->y.clear();
    }
    wall_i_.clear(); wall_j_.clear(); wall_sx_.clear(); wall_sy_.clear();
    const int nw = lattice_.size();
    std::uint32_t oi = 0;
    auto add_entry = [&](const WallSite& s, int record, double record_x) {
        wall_i_.push_back(oi);
        wall_j_.push_back(static_cast<std::uint32_t>(record) * 32u);
        wall_sx_.push_back(static_cast<std::int8_t>(-std::lround((s.x - record_x) / Lx)));
        wall_sy_.push_back(static_cast<std::int8_t>(-std::lround((s.y - wall_y_[s.index]) / Ly)));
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
    verlet_i_.resize(list_.pairs());
    for (int i = 0; i < n_; ++i)
        std::fill(verlet_i_.begin() + list_.first()[i], verlet_i_.begin() + list_.first()[i + 1],
                  static_cast<std::uint32_t>(i) * 32u);
    verlet_j_.resize(list_.pairs());
    for (std::size_t k = 0; k < list_.pairs(); ++k) verlet_j_[k] = static_cast<std::uint32_t>(list_.partner()[k]) * 32u;
}

// The wall spheres' records at the current step: position and velocity of their plane
// (the shearing plane's predicted velocity, as the flowing spheres' dashpot velocities).
void System::place_walls() {
    const int nw = lattice_.size();
    PairRecord* __restrict bottom = rec_.data() + n_;
    PairRecord* __restrict top = bottom + nw;
    const Vec4 ub = {0.0, 0.0, bottom_vz_, 0.0}, ut = {scene_.params.shear_speed, 0.0, top_vz_predicted_, 0.0};
    for (int w = 0; w < nw; ++w) {
        bottom[w].r = Vec4{wall_x_[w], wall_y_[w], bottom_z_, 0.0};
        bottom[w].u = ub;
        top[w].r = Vec4{wall_x_[w] + top_x_, wall_y_[w], top_z_, 0.0};
        top[w].u = ut;
    }
}

namespace {

// A sphere's record (position at +0, dashpot velocity at +4) from its offset o = 32 i
// in the contact and Verlet lists: the records are 64 bytes, the offsets count 32.
template <class Record>
inline const double* record_at(const Record* records, std::uint32_t o) {
    static_assert(sizeof(Record) == 64);
    return reinterpret_cast<const double*>(reinterpret_cast<const char*>(records) + 2 * std::size_t{o});
}

}  // namespace

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
namespace {

// Eight x y z 0 vectors (one per entry) into x, y and z registers of the eight, with
// 128-bit inserts, in-lane unpacks and two-source permutes.
__attribute__((always_inline)) inline void transpose8(const __m256d* d, __m512d& x, __m512d& y, __m512d& z) {
    const __m512d d01 = _mm512_insertf64x4(_mm512_castpd256_pd512(d[0]), d[1], 1);  // x0 y0 z0 0 x1 y1 z1 0
    const __m512d d23 = _mm512_insertf64x4(_mm512_castpd256_pd512(d[2]), d[3], 1);
    const __m512d d45 = _mm512_insertf64x4(_mm512_castpd256_pd512(d[4]), d[5], 1);
    const __m512d d67 = _mm512_insertf64x4(_mm512_castpd256_pd512(d[6]), d[7], 1);
    const __m512d a = _mm512_unpacklo_pd(d01, d23), b = _mm512_unpacklo_pd(d45, d67);  // x0 x2 z0 z2 x1 x3 z1 z3
    const __m512d c = _mm512_unpackhi_pd(d01, d23), e = _mm512_unpackhi_pd(d45, d67);  // y0 y2 0 0 y1 y3 0 0
    const __m512i first = _mm512_setr_epi64(0, 4, 1, 5, 8, 12, 9, 13), third = _mm512_setr_epi64(2, 6, 3, 7, 10, 14, 11, 15);
    x = _mm512_permutex2var_pd(a, first, b);
    y = _mm512_permutex2var_pd(c, first, e);
    z = _mm512_permutex2var_pd(a, third, b);
}

}  // namespace
#endif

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
// see contact_built_margin_), so it cannot be within reach while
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

// The contact list from the Verlet list and the positions in the records, with `margin`.
void System::build_contacts(double margin) {
    const double Lx = scene_.Lx, Ly = scene_.Ly;
    contact_built_margin_ = margin;
    const double reach = 1.0 + contact_built_margin_, reach2 = reach * reach * (1.0 + 1e-12);
    // Sized for the whole half list and the wall entries (+ 8: full-width stores), the
    // pairs filled branch-free: every entry is written, the count advances only for
    // those kept.
    const std::size_t pairs = list_.pairs(), walls = wall_j_.size(), size = pairs + walls + 8;
    if (contact_i_.size() < size) {
        for (auto* v : {&contact_i_, &contact_j_}) {
            if (v->capacity() < size) v->reserve(size + size / 8);  // not the doubling of resize
            v->resize(size);
        }
        for (auto* v : {&contact_sx_, &contact_sy_}) {
            if (v->capacity() < size) v->reserve(size + size / 8);
            v->resize(size);
        }
    }
    const std::uint32_t* __restrict vi = verlet_i_.data();
    const std::uint32_t* __restrict vj = verlet_j_.data();
    const std::int8_t* __restrict sx = list_.shift_x().data();
    const std::int8_t* __restrict sy = list_.shift_y().data();
    // The positions from the pair records (equal to x_, y_, z_).
    const PairRecord* __restrict P = rec_.data();
    std::uint32_t* __restrict ci = contact_i_.data();
    std::uint32_t* __restrict cj = contact_j_.data();
    std::int8_t* __restrict csx = contact_sx_.data();
    std::int8_t* __restrict csy = contact_sy_.data();
    std::size_t c = 0, k = 0;
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
    // Eight entries at a time: positions from the records' 32-byte halves, transposed;
    // the kept entries packed with register-form compresses.
    {
        const __m512d zLx = _mm512_set1_pd(Lx), zLy = _mm512_set1_pd(Ly), zreach2 = _mm512_set1_pd(reach2);
        for (; k + 8 <= pairs; k += 8) {
            __m256d d[8];
            for (int q = 0; q < 8; ++q) d[q] = _mm256_sub_pd(_mm256_load_pd(record_at(P, vi[k + q])), _mm256_load_pd(record_at(P, vj[k + q])));
            __m512d dx, dy, dz;
            transpose8(d, dx, dy, dz);
            const __m512i s8x = _mm512_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(sx + k)));
            const __m512i s8y = _mm512_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(sy + k)));
            dx = _mm512_fmadd_pd(_mm512_cvtepi32_pd(_mm512_castsi512_si256(s8x)), zLx, dx);
            dy = _mm512_fmadd_pd(_mm512_cvtepi32_pd(_mm512_castsi512_si256(s8y)), zLy, dy);
            const __m512d r2 = _mm512_fmadd_pd(dz, dz, _mm512_fmadd_pd(dy, dy, _mm512_mul_pd(dx, dx)));
            const __mmask8 keep = _mm512_cmp_pd_mask(r2, zreach2, _CMP_LT_OQ);
            const __m256i oi = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(vi + k));
            const __m256i oj = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(vj + k));
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(ci + c), _mm256_maskz_compress_epi32(keep, oi));
            _mm256_storeu_si256(reinterpret_cast<__m256i*>(cj + c), _mm256_maskz_compress_epi32(keep, oj));
            _mm_storel_epi64(reinterpret_cast<__m128i*>(csx + c), _mm512_cvtepi32_epi8(_mm512_maskz_compress_epi32(keep, s8x)));
            _mm_storel_epi64(reinterpret_cast<__m128i*>(csy + c), _mm512_cvtepi32_epi8(_mm512_maskz_compress_epi32(keep, s8y)));
            c += static_cast<std::size_t>(__builtin_popcount(keep));
        }
    }
#endif
    for (; k < pairs; ++k) {
        const double* ri = record_at(P, vi[k]);
        const double* rj = record_at(P, vj[k]);
        const double dx = ri[0] - rj[0] + sx[k] * Lx;
        const double dy = ri[1] - rj[1] + sy[k] * Ly;
        const double dz = ri[2] - rj[2];
        ci[c] = vi[k];
        cj[c] = vj[k];
        csx[c] = sx[k];
        csy[c] = sy[k];
        c += (std::fma(dz, dz, std::fma(dy, dy, dx * dx)) < reach2) ? 1 : 0;
    }
    // Then every wall entry: the Verlet criterion keeps them exact.
    wall_begin_ = c;
    std::copy(wall_i_.begin(), wall_i_.end(), ci + c);
    std::copy(wall_j_.begin(), wall_j_.end(), cj + c);
    std::copy(wall_sx_.begin(), wall_sx_.end(), csx + c);
    std::copy(wall_sy_.begin(), wall_sy_.end(), csy + c);
    c += walls;
    contacts_ = c;
    ++contact_builds_;
    // The reference of run()'s displacement check, and how far it lies from the Verlet
    // list's (run() bounds a sphere's displacement since the Verlet build by its
    // displacement since this build plus this distance).
    double offset2 = 0.0;
    for (int i = 0; i < n_; ++i) {
        cref_[i] = P[i].r;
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

namespace {

// The force of a register (or one) of listed entries, on their first spheres (-g on the
// second), from the differences of the two ends' positions (d, shifts applied) and
// dashpot velocities (u): the pair geometry and the law, written once for every width.
template <class Ops>
struct EntryForce {
    typename Ops::V gx, gy, gz, overlap, fn;
    typename Ops::V dissipated;  // by the dashpot over the step (Energy only)
};
template <bool Energy = false, class Ops, class V = typename Ops::V>
inline EntryForce<Ops> entry_force(const Ops& o, const LinearSpringDashpot& law, V dx, V dy, V dz, V ux, V uy, V uz) {
    const V r2 = o.add(o.add(o.mul(dx, dx), o.mul(dy, dy)), o.mul(dz, dz));
    const V inv_r = o.rsqrt(r2);
    const V overlap = o.sub(o.set1(1.0), o.mul(r2, inv_r));
    const V nx = o.mul(dx, inv_r), ny = o.mul(dy, inv_r), nz = o.mul(dz, inv_r);
    const V vn = o.add(o.add(o.mul(ux, nx), o.mul(uy, ny)), o.mul(uz, nz));
    const V fn = law.normal_force(o, overlap, vn);
    if constexpr (Energy) return {o.mul(fn, nx), o.mul(fn, ny), o.mul(fn, nz), overlap, fn, law.dissipation(o, overlap, vn)};
    else return {o.mul(fn, nx), o.mul(fn, ny), o.mul(fn, nz), overlap, fn, o.set1(0.0)};
}

}  // namespace

template <bool Gravity, bool Started, bool Energy>
double System::compute_forces() {
    const int n = n_;
    Vec4* __restrict F = force_.data();
    const int nw = lattice_.size();
    const double weight = Gravity ? -scene_.mass * scene_.params.gravity : 0.0;
    if constexpr (!Started)
        for (int i = 0; i < n; ++i) F[i] = Vec4{0.0, 0.0, weight, 0.0};
    for (int w = n; w < n + 2 * nw; ++w) F[w] = Vec4{0.0, 0.0, 0.0, 0.0};
    place_walls();
    const double Lx = scene_.Lx, Ly = scene_.Ly;
    // Every entry of the flat contact list (entry k: sphere contact_i_[k] against sphere
    // or wall sphere contact_j_[k], the entries that can be in reach, see
    // build_contacts), in two segments, the pairs of flowing spheres [0, wall_begin_)
    // and the wall entries after them (a wall sphere is infinitely heavy: the dashpot of
    // m_eff = m, not m/2), each in chunks of force_chunk entries. A chunk goes through
    // up to three passes, branch-free, the results kept in L1-sized buffers:
    //  - reach (AVX-512 only): the entries within the half-step reach of a force now,
    //    r < 1 + dt max|u_i - u_j| / 2, with their position differences. In the dense
    //    state about 30 % of the contact list; the others would give exactly zero (see
    //    contact_law.hpp).
    //  - force: the law for those entries; the nonzero forces are kept, in list order.
    //  - Newton: each kept force added to both ends (Newton's third law), in list order,
    //    so the sums are a fixed function of the state and the list.
    // The segment [begin, end) with one law.
    double dissipated = 0.0;  // by the dashpots over the step (Energy only)
    auto segment = [&](const LinearSpringDashpot law_in, double reach, std::size_t begin, std::size_t end) -> double {
        // Local copies, so that the compiler keeps them in registers: stores through the
        // buffers (vector types may alias anything) would otherwise force reloads.
        const LinearSpringDashpot law = law_in;
        std::int8_t const* __restrict sx = contact_sx_.data();
        std::int8_t const* __restrict sy = contact_sy_.data();
        std::uint32_t const* __restrict pi = contact_i_.data();
        std::uint32_t const* __restrict pj = contact_j_.data();
        double* __restrict Gx = kept_.gx.data();
        double* __restrict Gy = kept_.gy.data();
        double* __restrict Gz = kept_.gz.data();
        std::uint32_t* __restrict Gi = kept_.i.data();
        std::uint32_t* __restrict Gj = kept_.j.data();
        const PairRecord* __restrict P = rec_.data();
        Vec4* __restrict slots = force_.data();
        auto rec_at = [P](std::uint32_t o) { return record_at(P, o); };
        auto force_at = [slots](std::uint32_t o) { return reinterpret_cast<Vec4*>(reinterpret_cast<char*>(slots) + o); };
        std::size_t kept = 0;  // entries in the kept buffers
        double max_overlap = 0.0;
        auto newton_pass = [&]() __attribute__((always_inline)) {
            for (std::size_t q = 0; q < kept; ++q) {
                const Vec4 g = {Gx[q], Gy[q], Gz[q], 0.0};
                *force_at(Gi[q]) += g;
                *force_at(Gj[q]) -= g;
            }
            kept = 0;
        };
        // One entry, any processor.
        [[maybe_unused]] auto entry = [&](std::size_t k) __attribute__((always_inline)) {
            const double* ri = rec_at(pi[k]);
            const double* rj = rec_at(pj[k]);
            const EntryForce<simd::Scalar> g =
                entry_force<Energy>(simd::Scalar{}, law, ri[0] - rj[0] + sx[k] * Lx, ri[1] - rj[1] + sy[k] * Ly, ri[2] - rj[2],
                            ri[4] - rj[4], ri[5] - rj[5], ri[6] - rj[6]);
            Gx[kept] = g.gx; Gy[kept] = g.gy; Gz[kept] = g.gz;
            Gi[kept] = pi[k]; Gj[kept] = pj[k];
            ++kept;
            max_overlap = std::max(max_overlap, g.overlap);
            if constexpr (Energy) dissipated += g.dissipated;
        };
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
        // Eight entries at a time. The reach pass reads the 32-byte position halves of
        // the records, the force pass the dashpot halves: each 8 x 4 block is turned
        // into x, y, z registers of the eight entries with 128-bit inserts, in-lane
        // unpacks and two-source permutes (contiguous loads and shuffles, no gathers).
        const simd::Avx512 o;
        const double reach2 = reach * reach * (1.0 + 1e-12);
        const __m512d zLx = o.set1(Lx), zLy = o.set1(Ly), zreach2 = o.set1(reach2);
        __m512d zmax = o.set1(0.0), zdiss = o.set1(0.0);
        double* __restrict Ax = reach_.dx.data();
        double* __restrict Ay = reach_.dy.data();
        double* __restrict Az = reach_.dz.data();
        std::uint32_t* __restrict Ai = reach_.i.data();
        std::uint32_t* __restrict Aj = reach_.j.data();
        for (std::size_t b = begin; b < end; b += force_chunk) {
            const std::size_t e = std::min(end, b + force_chunk);
            // Reach pass.
            std::size_t m = 0, k = b;
            for (; k + 8 <= e; k += 8) {
                __m256d d[8];
                for (int q = 0; q < 8; ++q) d[q] = _mm256_sub_pd(_mm256_load_pd(rec_at(pi[k + q])), _mm256_load_pd(rec_at(pj[k + q])));
                __m512d dx, dy, dz;
                transpose8(d, dx, dy, dz);
                // Periodic images (s L is exact, so the fused form rounds as s L + d).
                dx = o.fmadd(_mm512_cvtepi32_pd(_mm256_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(sx + k)))), zLx, dx);
                dy = o.fmadd(_mm512_cvtepi32_pd(_mm256_cvtepi8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(sy + k)))), zLy, dy);
                const __m512d r2 = o.add(o.add(o.mul(dx, dx), o.mul(dy, dy)), o.mul(dz, dz));
                const __mmask8 in = _mm512_cmp_pd_mask(r2, zreach2, _CMP_NGE_UQ);  // NaN in, to be seen
                // Register-form compresses (the memory form is microcoded and slow on AMD).
                _mm512_storeu_pd(Ax + m, _mm512_maskz_compress_pd(in, dx));
                _mm512_storeu_pd(Ay + m, _mm512_maskz_compress_pd(in, dy));
                _mm512_storeu_pd(Az + m, _mm512_maskz_compress_pd(in, dz));
                _mm256_storeu_si256(reinterpret_cast<__m256i*>(Ai + m), _mm256_maskz_compress_epi32(in, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(pi + k))));
                _mm256_storeu_si256(reinterpret_cast<__m256i*>(Aj + m), _mm256_maskz_compress_epi32(in, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(pj + k))));
                m += static_cast<std::size_t>(__builtin_popcount(in));
            }
            for (; k < e; ++k) {
                const double* ri = rec_at(pi[k]);
                const double* rj = rec_at(pj[k]);
                const double dx = ri[0] - rj[0] + sx[k] * Lx, dy = ri[1] - rj[1] + sy[k] * Ly, dz = ri[2] - rj[2];
                Ax[m] = dx; Ay[m] = dy; Az[m] = dz; Ai[m] = pi[k]; Aj[m] = pj[k];
                m += (dx * dx + dy * dy + dz * dz < reach2) ? 1 : 0;
            }
            // Padding to a whole register: two ends at rest two diameters apart (zero force).
            for (; m % 8 != 0; ++m) {
                Ax[m] = 2.0; Ay[m] = 0.0; Az[m] = 0.0; Ai[m] = 0; Aj[m] = 0;
            }
            // Force pass.
            for (std::size_t q = 0; q < m; q += 8) {
                __m256d d[8];
                for (int t = 0; t < 8; ++t) d[t] = _mm256_sub_pd(_mm256_load_pd(rec_at(Ai[q + t]) + 4), _mm256_load_pd(rec_at(Aj[q + t]) + 4));
                __m512d ux, uy, uz;
                transpose8(d, ux, uy, uz);
                const EntryForce<simd::Avx512> g =
                    entry_force<Energy>(o, law, _mm512_loadu_pd(Ax + q), _mm512_loadu_pd(Ay + q), _mm512_loadu_pd(Az + q), ux, uy, uz);
                zmax = o.max(zmax, g.overlap);
                if constexpr (Energy) zdiss = o.add(zdiss, g.dissipated);
                const __mmask8 nonzero = _mm512_cmp_pd_mask(g.fn, o.set1(0.0), _CMP_NEQ_UQ);  // NaN kept, to be seen
                _mm512_storeu_pd(Gx + kept, _mm512_maskz_compress_pd(nonzero, g.gx));
                _mm512_storeu_pd(Gy + kept, _mm512_maskz_compress_pd(nonzero, g.gy));
                _mm512_storeu_pd(Gz + kept, _mm512_maskz_compress_pd(nonzero, g.gz));
                _mm256_storeu_si256(reinterpret_cast<__m256i*>(Gi + kept), _mm256_maskz_compress_epi32(nonzero, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(Ai + q))));
                _mm256_storeu_si256(reinterpret_cast<__m256i*>(Gj + kept), _mm256_maskz_compress_epi32(nonzero, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(Aj + q))));
                kept += static_cast<std::size_t>(__builtin_popcount(nonzero));
            }
            newton_pass();
        }
        alignas(64) double lanes[8];
        _mm512_store_pd(lanes, zmax);
        for (const double l : lanes) max_overlap = std::max(max_overlap, l);
        if constexpr (Energy) {
            _mm512_store_pd(lanes, zdiss);
            for (const double l : lanes) dissipated += l;
        }
#elif defined(__AVX2__)
        // Four entries at a time, every one through the law: each entry's record
        // differences (r_i - r_j and u_i - u_j, as x y z pad) transposed into x, y and z
        // registers of the four (contiguous loads and shuffles, no gathers).
        (void)reach;
        const simd::Avx2 o;
        auto transpose = [](__m256d d0, __m256d d1, __m256d d2, __m256d d3, __m256d& x, __m256d& y, __m256d& z) __attribute__((always_inline)) {
            const __m256d t0 = _mm256_unpacklo_pd(d0, d1);  // x0 x1 z0 z1
            const __m256d t1 = _mm256_unpackhi_pd(d0, d1);  // y0 y1 w0 w1
            const __m256d t2 = _mm256_unpacklo_pd(d2, d3);  // x2 x3 z2 z3
            const __m256d t3 = _mm256_unpackhi_pd(d2, d3);  // y2 y3 w2 w3
            x = _mm256_permute2f128_pd(t0, t2, 0x20);
            y = _mm256_permute2f128_pd(t1, t3, 0x20);
            z = _mm256_permute2f128_pd(t0, t2, 0x31);
        };
        const __m256d vLx = o.set1(Lx), vLy = o.set1(Ly);
        __m256d vmax = o.set1(0.0), vdiss = o.set1(0.0);
        for (std::size_t b = begin; b < end; b += force_chunk) {
            const std::size_t e = std::min(end, b + force_chunk);
            std::size_t k = b;
            for (; k + 4 <= e; k += 4) {
                const double *ri0 = rec_at(pi[k]), *ri1 = rec_at(pi[k + 1]), *ri2 = rec_at(pi[k + 2]), *ri3 = rec_at(pi[k + 3]);
                const double *rj0 = rec_at(pj[k]), *rj1 = rec_at(pj[k + 1]), *rj2 = rec_at(pj[k + 2]), *rj3 = rec_at(pj[k + 3]);
                __m256d dx, dy, dz, ux, uy, uz;
                transpose(o.sub(_mm256_load_pd(ri0), _mm256_load_pd(rj0)), o.sub(_mm256_load_pd(ri1), _mm256_load_pd(rj1)),
                          o.sub(_mm256_load_pd(ri2), _mm256_load_pd(rj2)), o.sub(_mm256_load_pd(ri3), _mm256_load_pd(rj3)), dx, dy, dz);
                transpose(o.sub(_mm256_load_pd(ri0 + 4), _mm256_load_pd(rj0 + 4)), o.sub(_mm256_load_pd(ri1 + 4), _mm256_load_pd(rj1 + 4)),
                          o.sub(_mm256_load_pd(ri2 + 4), _mm256_load_pd(rj2 + 4)), o.sub(_mm256_load_pd(ri3 + 4), _mm256_load_pd(rj3 + 4)), ux, uy, uz);
                std::int32_t sxk, syk;
                std::memcpy(&sxk, sx + k, 4);
                std::memcpy(&syk, sy + k, 4);
                dx = o.fmadd(_mm256_cvtepi32_pd(_mm_cvtepi8_epi32(_mm_cvtsi32_si128(sxk))), vLx, dx);
                dy = o.fmadd(_mm256_cvtepi32_pd(_mm_cvtepi8_epi32(_mm_cvtsi32_si128(syk))), vLy, dy);
                const EntryForce<simd::Avx2> g = entry_force<Energy>(o, law, dx, dy, dz, ux, uy, uz);
                vmax = o.max(vmax, g.overlap);
                if constexpr (Energy) vdiss = o.add(vdiss, g.dissipated);
                _mm256_storeu_pd(Gx + kept, g.gx);
                _mm256_storeu_pd(Gy + kept, g.gy);
                _mm256_storeu_pd(Gz + kept, g.gz);
                std::memcpy(Gi + kept, pi + k, 4 * sizeof(std::uint32_t));
                std::memcpy(Gj + kept, pj + k, 4 * sizeof(std::uint32_t));
                kept += 4;
            }
            for (; k < e; ++k) entry(k);
            newton_pass();
        }
        alignas(32) double lanes[4];
        _mm256_store_pd(lanes, vmax);
        for (const double l : lanes) max_overlap = std::max(max_overlap, l);
        if constexpr (Energy) {
            _mm256_store_pd(lanes, vdiss);
            for (const double l : lanes) dissipated += l;
        }
#else
        (void)reach;
        for (std::size_t b = begin; b < end; b += force_chunk) {
            const std::size_t e = std::min(end, b + force_chunk);
            for (std::size_t k = b; k < e; ++k) entry(k);
            newton_pass();
        }
#endif
        return max_overlap;
    };
    // The half-step reach of a force (contact_law.hpp: |h| = dt |v_n| / 2): between two
    // flowing spheres |v_n| <= 2 max|u|, against a wall sphere max|u| + its plane's speed.
    const double max_overlap = std::max(
        segment(pair_law_, 1.0 + scene_.dt * speed_bound_, 0, wall_begin_),
        segment(wall_law_, 1.0 + 0.5 * scene_.dt * (speed_bound_ + plane_speed(top_vz_predicted_)), wall_begin_, contacts_));

    // The grains' forces on the planes: the sums over their wall spheres' slots.
    Vec4 bottom = {0.0, 0.0, 0.0, 0.0}, top = {0.0, 0.0, 0.0, 0.0};
    for (int w = 0; w < nw; ++w) {
        bottom += F[n + w];
        top += F[n + nw + w];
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
// contact list's build, squared dashpot speed).
template <int Kicks, bool Gravity>
System::Drift System::kick_drift() {
    const double dt = scene_.dt, h = 0.5 * dt / scene_.mass;
    // The force slots, once read, start the next force sum (the weight, or zero).
    const Vec4 start = {0.0, 0.0, Gravity ? -scene_.mass * scene_.params.gravity : 0.0, 0.0};
    PairRecord* __restrict rec = rec_.data();
    Vec4* __restrict vel = vel_.data();
    Vec4* __restrict F = force_.data();
    const Vec4* __restrict ref = cref_.data();
    // One sphere: returns its squared displacement since the contact list's build and
    // its squared dashpot speed, as x y z 0 vectors of squares.
    auto sphere = [&](int i, Vec4& e2, Vec4& u2) __attribute__((always_inline)) {
        const Vec4 f = F[i];
        F[i] = start;
        Vec4 v = vel[i] + h * f;
        if constexpr (Kicks == 2) v += h * f;
        const Vec4 u = v + h * f;
        const Vec4 r = rec[i].r + dt * v;
        vel[i] = v;
        rec[i].r = r;
        rec[i].u = u;
        const Vec4 e = r - ref[i];
        e2 = e * e;
        u2 = u * u;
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
        mu = _mm256_max_pd(mu, sums4(u0, u1, u2, u3));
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
    }
    return {max_c2, max_u2};
}

void System::kick() {
    const double h = 0.5 * scene_.dt / scene_.mass;
    Vec4* __restrict vel = vel_.data();
    const Vec4* __restrict F = force_.data();
    for (int i = 0; i < n_; ++i) vel[i] += h * F[i];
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

template <bool Gravity, bool Energy>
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
            for (int i = 0; i < n_; ++i) sum_z_before += z_[i];
        top_z_before = top_z_;
        Fz_bottom_before = Fz_bottom_;
        Fx_top_before = Fx_top_;
        bottom_z_before = bottom_z_;
        top_z_step = top_z_;
    }
    Drift drift = kick_drift<1, Gravity>();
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
        } else if (2.0 * moved + dt * speed_bound_ >= contact_built_margin_) {
            build_contacts();
        }
        const double dissipated = compute_forces<Gravity, true, Energy>();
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
        if (s + 1 < steps) drift = kick_drift<2, Gravity>();  // the end of this step and the start of the next
        else kick();
    }
    unpack_state();
    if constexpr (Energy) {
        if constexpr (Gravity) {
            double sum_z = 0.0;
            for (int i = 0; i < n_; ++i) sum_z += z_[i];
            acc.work_gravity = -scene_.mass * scene_.params.gravity * (sum_z - sum_z_before) -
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
    if (energy_on_) {
        if (gravity) run<true, true>(steps, sums);
        else run<false, true>(steps, sums);
    } else {
        if (gravity) run<true, false>(steps, sums);
        else run<false, false>(steps, sums);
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
    energy_.elastic_start = elastic_energy();
}

EnergyAccount System::energy_account() const {
    EnergyAccount e = energy_;
    e.kinetic_end = kinetic_energy() + plane_kinetic_energy();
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
    s.contact_margin = contact_built_margin_;
    s.max_overlap = max_overlap_;
    s.contact_builds = contact_builds_;
    s.energy_on = energy_on_;
    s.energy = energy_;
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
    const std::vector<int>& order = list_.sort_by_cell(x_ref_, y_ref_, z_ref_, scene_.Lx, scene_.Ly, 1.0 + skin_);
    for (int k = 0; k < n_; ++k)
        if (order[k] != k) throw std::invalid_argument("checkpoint: the list's reference positions are not in cell order");
    build_from_references();
    // The contact list from the positions of its own build, then the current ones.
    pack_state();
    for (int i = 0; i < n_; ++i) rec_[i].r = Vec4{s.x_contact[i], s.y_contact[i], s.z_contact[i], 0.0};
    build_contacts(s.contact_margin);
    for (int i = 0; i < n_; ++i) rec_[i].r = Vec4{x_[i], y_[i], z_[i], 0.0};
    max_overlap_ = s.max_overlap;
    rebuilds_ = s.rebuilds;
    contact_builds_ = s.contact_builds;
}

double System::kinetic_energy() const {
    double sum = 0.0;
    for (int i = 0; i < n_; ++i) sum += vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i];
    return 0.5 * scene_.mass * sum;
}

double System::plane_kinetic_energy() const { return 0.5 * scene_.plane_mass * top_vz_ * top_vz_; }

double System::elastic_energy() const {
    double e = 0.0;
    const auto& first = list_.first();
    for (int i = 0; i < n_; ++i)
        for (int k = first[i]; k < first[i + 1]; ++k) {
            const int j = list_.partner()[k];
            const double dx = x_[i] - x_[j] + list_.shift_x()[k] * scene_.Lx;
            const double dy = y_[i] - y_[j] + list_.shift_y()[k] * scene_.Ly;
            const double dz = z_[i] - z_[j];
            const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
            if (r < 1.0) e += pair_law_.elastic_energy(1.0 - r);
        }
    auto walls = [&](const WallPairs& w, double wx0, double wz) {
        for (std::size_t k = 0; k < w.particle.size(); ++k) {
            const int i = w.particle[k];
            const double dx = x_[i] - (w.x[k] + wx0), dy = y_[i] - w.y[k], dz = z_[i] - wz;
            const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
            if (r < 1.0) e += wall_law_.elastic_energy(1.0 - r);
        }
    };
    walls(bottom_, 0.0, bottom_z_);
    walls(top_, top_x_, top_z_);
    return e;
}

Eigen::Vector3d System::momentum() const {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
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
    b += (kept_.gx.capacity() * 3) * sizeof(double) + (kept_.i.capacity() * 2) * sizeof(std::uint32_t);
    b += (verlet_i_.capacity() + verlet_j_.capacity() + wall_i_.capacity() + wall_j_.capacity()) * sizeof(std::uint32_t) + wall_sx_.capacity() +
         wall_sy_.capacity() + (wall_x_.capacity() + wall_y_.capacity()) * sizeof(double);
    b += (contact_i_.capacity() + contact_j_.capacity()) * sizeof(std::uint32_t);
    b += contact_sx_.capacity() + contact_sy_.capacity();
    b += (bottom_.particle.capacity() + top_.particle.capacity()) * sizeof(int);
    b += (list_.first().capacity() + list_.partner().capacity()) * sizeof(int);
    b += list_.shift_x().capacity() + list_.shift_y().capacity();
    b += (static_cast<std::size_t>(list_.cells_x()) * list_.cells_y() * list_.cells_z() + 1 + 3 * n_) * sizeof(int);
    return b;
}

}  // namespace vibroshear
