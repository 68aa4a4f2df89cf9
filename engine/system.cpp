#include "engine/system.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "engine/random.hpp"

#if defined(__AVX2__)
#include <immintrin.h>
#endif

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
    update_planes();
    reset_dashpot_velocities();
    top_vz_predicted_ = top_vz_;
    update_speed_bound();
    rebuild_neighbours();
    if (scene_.params.gravity > 0) compute_forces<true>();
    else compute_forces<false>();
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

void System::update_speed_bound() {
    double m = 0.0;
    for (int i = 0; i < n_; ++i) m = std::max(m, vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i]);
    speed_bound_ = std::sqrt(m);
}

void System::reset_dashpot_velocities() {
    rec_.resize(n_);
    force_.resize(n_);
    for (int i = 0; i < n_; ++i) {
        rec_[i].ux = vx_[i];
        rec_[i].uy = vy_[i];
        rec_[i].uz = vz_[i];
        rec_[i].pad0 = rec_[i].pad1 = 0.0;
    }
}

void System::pack_positions() {
    for (int i = 0; i < n_; ++i) {
        rec_[i].x = x_[i];
        rec_[i].y = y_[i];
        rec_[i].z = z_[i];
    }
}

void System::permute(const std::vector<int>& order) {
    auto& tmp = scratch_;
    tmp.resize(n_);
    for (auto* v : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &fx_, &fy_, &fz_}) {
        for (int k = 0; k < n_; ++k) tmp[k] = (*v)[order[k]];
        v->swap(tmp);
    }
    // The dashpot velocities live only in rec_ (positions are repacked by build_lists).
    for (double PairRecord::*u : {&PairRecord::ux, &PairRecord::uy, &PairRecord::uz}) {
        for (int k = 0; k < n_; ++k) tmp[k] = rec_[order[k]].*u;
        for (int k = 0; k < n_; ++k) rec_[k].*u = tmp[k];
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
    permute(list_.sort_by_cell(x_, y_, z_, Lx, Ly, scene_.cutoff));
    build_lists();
}

void System::build_lists() {
    list_.build(x_, y_, z_);
    pack_positions();
    x_ref_ = x_; y_ref_ = y_; z_ref_ = z_;
    bottom_z_ref_ = bottom_z_;
    top_z_ref_ = top_z_;
    top_x_ref_ = top_x_;
    ++rebuilds_;
    build_contacts();

    const double rc = scene_.cutoff, rc2 = rc * rc;
    for (WallPairs* w : {&bottom_, &top_}) {
        w->particle.clear(); w->x.clear(); w->y.clear();
    }
    for (int i = 0; i < n_; ++i) {
        const double db = z_[i] - bottom_z_, dt = top_z_ - z_[i];
        if (std::abs(db) < rc) {
            sites_.clear();
            lattice_.sites_within(x_[i], y_[i], 0.0, std::sqrt(rc2 - db * db), sites_);
            for (const WallSite& s : sites_) {
                bottom_.particle.push_back(i); bottom_.x.push_back(s.x); bottom_.y.push_back(s.y);
            }
        }
        if (std::abs(dt) < rc) {
            sites_.clear();
            lattice_.sites_within(x_[i], y_[i], top_x_, std::sqrt(rc2 - dt * dt), sites_);
            for (const WallSite& s : sites_) {
                top_.particle.push_back(i); top_.x.push_back(s.x - top_x_); top_.y.push_back(s.y);
            }
        }
    }
}

// The contact list: a second level below the Verlet list. Of the half list's entries
// (pairs closer than d + skin at the list's build) only about 60 % are within reach of a
// force at any step (the contact list keeps about 70 % in the dense state); the force and Newton passes run over the contact list instead, the
// entries closer than d + contact_margin when it was built, kept in the half list's order
// with their rows, so the per-sphere sums add the same nonzero terms in the same order.
//
// Exactness: a listed pair interacts only while it overlaps or is within the dashpot's
// half-step reach, r < d + dt speed_bound (|v_n| <= 2 speed_bound; contact_law.hpp); a
// left-out pair then yields a force of exactly zero. A pair left out was at least
// d + margin apart at the build (margin: contact_margin, or 2 dt speed_bound if larger,
// see contact_built_margin_), so it cannot be within reach while
// 2 max_displacement + dt speed_bound < margin, max_displacement being the
// largest displacement of a sphere since the build (run() tracks it against cx_ref_ ..;
// the build keeps a relative 1e-12 more, against rounding). run() rebuilds the contact
// list as soon as that bound fails, and every Verlet build rebuilds it. It is a pure
// function of the positions and the half list at its build, and save() / restore()
// rebuild both, so resumed runs continue bit for bit.
void System::build_contacts() {
    const double Lx = scene_.Lx, Ly = scene_.Ly;
    // The margin of this build: contact_margin, or more when the dashpot's reach alone
    // would exceed it (fast spheres), so that the list is valid at least at this step.
    contact_built_margin_ = std::max(contact_margin, 2.0 * scene_.dt * speed_bound_);
    const double reach = 1.0 + contact_built_margin_, reach2 = reach * reach * (1.0 + 1e-12);
    // Sized for the whole half list (each entry written at most where it stands), filled
    // branch-free: every entry is written, the count advances only for those kept.
    const std::size_t pairs = list_.pairs();
    if (contact_i_.size() < pairs) {
        for (auto* v : {&contact_i_, &contact_j_}) {
            if (v->capacity() < pairs) v->reserve(pairs + pairs / 8);  // not the doubling of resize
            v->resize(pairs);
        }
        for (auto* v : {&contact_sx_, &contact_sy_}) {
            if (v->capacity() < pairs) v->reserve(pairs + pairs / 8);
            v->resize(pairs);
        }
    }
    contact_first_.resize(n_ + 1);
    const int* __restrict first = list_.first().data();
    const int* __restrict partner = list_.partner().data();
    const std::int8_t* __restrict sx = list_.shift_x().data();
    const std::int8_t* __restrict sy = list_.shift_y().data();
    // The positions from the pair records (equal to x_, y_, z_; one cache line per sphere).
    const PairRecord* __restrict P = rec_.data();
    std::uint32_t* __restrict ci = contact_i_.data();
    std::uint32_t* __restrict cj = contact_j_.data();
    std::int8_t* __restrict csx = contact_sx_.data();
    std::int8_t* __restrict csy = contact_sy_.data();
    int* __restrict cfirst = contact_first_.data();
    std::size_t c = 0;
    for (int i = 0; i < n_; ++i) {
        cfirst[i] = static_cast<int>(c);
        const double xi = P[i].x, yi = P[i].y, zi = P[i].z;
        const std::uint32_t oi = static_cast<std::uint32_t>(i) * 32u;
        for (int k = first[i]; k < first[i + 1]; ++k) {
            const int j = partner[k];
            const double dx = xi - P[j].x + sx[k] * Lx, dy = yi - P[j].y + sy[k] * Ly, dz = zi - P[j].z;
            ci[c] = oi;
            cj[c] = static_cast<std::uint32_t>(j) * 32u;
            csx[c] = sx[k];
            csy[c] = sy[k];
            c += (dx * dx + dy * dy + dz * dz < reach2) ? 1 : 0;
        }
    }
    cfirst[n_] = static_cast<int>(c);
    contacts_ = c;
    cx_ref_ = x_; cy_ref_ = y_; cz_ref_ = z_;
}

// Conservative. A pair at least d + skin apart at the build can only interact (overlap,
// or within the dashpot's half-step reach, see contact_law.hpp) once the two
// displacements plus that reach add up to the skin; a wall pair likewise with the
// sphere's and the plane's displacements.
bool System::lists_stale(double max_displacement) const {
    const double skin = scene_.params.skin, dt = scene_.dt;
    if (2.0 * max_displacement + dt * speed_bound_ >= skin) return true;
    const double bottom = std::abs(bottom_z_ - bottom_z_ref_);
    const double tx = top_x_ - top_x_ref_, tz = top_z_ - top_z_ref_;
    const double top = std::sqrt(tx * tx + tz * tz);
    const double plane_speed = std::max(std::abs(bottom_vz_), std::hypot(scene_.params.shear_speed, top_vz_predicted_));
    return max_displacement + std::max(bottom, top) + 0.5 * dt * (speed_bound_ + plane_speed) >= skin;
}

namespace {

// The force of one listed pair (on i; -g on j), branch-free: zero for a pair out of
// reach (see contact_law.hpp). The scalar form of the 4-wide kernel below, for the
// list's last pairs and for processors without AVX2.
struct PairForce {
    double gx, gy, gz, overlap;
};
inline PairForce pair_force(const LinearSpringDashpot& law, double dx, double dy, double dz, double dux, double duy,
                            double duz) {
    const double r2 = dx * dx + dy * dy + dz * dz;
    const double inv_r = 1.0 / std::sqrt(r2);
    const double overlap = 1.0 - r2 * inv_r;
    const double nx = dx * inv_r, ny = dy * inv_r, nz = dz * inv_r;
    const double vn = dux * nx + duy * ny + duz * nz;
    const double fn = law.normal_force(overlap, vn);
    return {fn * nx, fn * ny, fn * nz, overlap};
}

}  // namespace

template <bool Gravity, bool Unpack>
void System::compute_forces() {
    const int n = n_;
    const PairRecord* __restrict P = rec_.data();
    ForceRecord* __restrict F = force_.data();
    const double weight = Gravity ? -scene_.mass * scene_.params.gravity : 0.0;
    for (int i = 0; i < n; ++i) F[i] = {0.0, 0.0, weight, 0.0};
    double max_overlap = 0.0;
    const double Lx = scene_.Lx, Ly = scene_.Ly;
    const LinearSpringDashpot law = pair_law_;
    // Pairs of flowing spheres, in two passes over the flat contact list (entry k:
    // spheres contact_i_[k], contact_j_[k], in row order; the half list's entries that
    // can be in reach, see build_contacts): the first computes every entry's force,
    // branch-free (zero for a pair out of reach: see contact_law.hpp); the second adds
    // each to both spheres (Newton's third law) row by row, in list order, so the sums
    // are a fixed function of the state and the list.
    const std::size_t pairs = contacts_;
    const std::int8_t* __restrict sx = contact_sx_.data();
    const std::int8_t* __restrict sy = contact_sy_.data();
    const std::uint32_t* __restrict pi = contact_i_.data();
    const std::uint32_t* __restrict pj = contact_j_.data();
    // A sphere's records from its offset o = 32 i: the pair record at 2 o, the force at o.
    auto rec_at = [P](std::uint32_t o) { return reinterpret_cast<const double*>(reinterpret_cast<const char*>(P) + 2 * std::size_t{o}); };
    auto force_at = [F](std::uint32_t o) { return reinterpret_cast<double*>(reinterpret_cast<char*>(F) + o); };
    // The force of every listed pair, on its first sphere.
    if (pair_force_.capacity() < pairs) pair_force_.reserve(pairs + pairs / 8);
    pair_force_.resize(pairs);
    ForceRecord* __restrict G = pair_force_.data();
    std::size_t k = 0;
#if defined(__AVX2__)
    // Four pairs at a time in 256-bit registers: each pair's record differences
    // (r_i - r_j and u_i - u_j, as x y z pad) are transposed into x, y and z vectors of
    // the four pairs (the GROMACS / LAMMPS-INTEL way: contiguous loads and shuffles, no
    // gathers), the law is evaluated once for the four, and the forces are transposed
    // back into four x y z 0 records.
    //
    // The forces are stored per pair; the Newton pass below adds them to both spheres.
    {
        const __m256d vLx = _mm256_set1_pd(Lx), vLy = _mm256_set1_pd(Ly);
        const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
        [[maybe_unused]] const __m256d half = _mm256_set1_pd(0.5), three_halves = _mm256_set1_pd(1.5);
        const __m256d mhdt = _mm256_set1_pd(-0.5 * law.dt), vk = _mm256_set1_pd(law.k);
        const __m256d vc = _mm256_set1_pd(law.c / law.dt);
        __m256d vmax = zero;
        // x y z of four records' differences d0..d3 (the pads are dropped).
        auto transpose3 = [](__m256d d0, __m256d d1, __m256d d2, __m256d d3, __m256d& ox, __m256d& oy, __m256d& oz) {
            const __m256d t0 = _mm256_unpacklo_pd(d0, d1);  // x0 x1 z0 z1
            const __m256d t1 = _mm256_unpackhi_pd(d0, d1);  // y0 y1 w0 w1
            const __m256d t2 = _mm256_unpacklo_pd(d2, d3);  // x2 x3 z2 z3
            const __m256d t3 = _mm256_unpackhi_pd(d2, d3);  // y2 y3 w2 w3
            ox = _mm256_permute2f128_pd(t0, t2, 0x20);
            oy = _mm256_permute2f128_pd(t1, t3, 0x20);
            oz = _mm256_permute2f128_pd(t0, t2, 0x31);
        };
        auto block = [&](std::size_t b) __attribute__((always_inline)) {
            const std::uint32_t i0 = pi[b], i1 = pi[b + 1], i2 = pi[b + 2], i3 = pi[b + 3];
            const std::uint32_t j0 = pj[b], j1 = pj[b + 1], j2 = pj[b + 2], j3 = pj[b + 3];
            const double *ri0 = rec_at(i0), *ri1 = rec_at(i1), *ri2 = rec_at(i2), *ri3 = rec_at(i3);
            const double *rj0 = rec_at(j0), *rj1 = rec_at(j1), *rj2 = rec_at(j2), *rj3 = rec_at(j3);
            __m256d dx, dy, dz, ux, uy, uz;
            transpose3(_mm256_sub_pd(_mm256_load_pd(ri0), _mm256_load_pd(rj0)),
                       _mm256_sub_pd(_mm256_load_pd(ri1), _mm256_load_pd(rj1)),
                       _mm256_sub_pd(_mm256_load_pd(ri2), _mm256_load_pd(rj2)),
                       _mm256_sub_pd(_mm256_load_pd(ri3), _mm256_load_pd(rj3)), dx, dy, dz);
            transpose3(_mm256_sub_pd(_mm256_load_pd(ri0 + 4), _mm256_load_pd(rj0 + 4)),
                       _mm256_sub_pd(_mm256_load_pd(ri1 + 4), _mm256_load_pd(rj1 + 4)),
                       _mm256_sub_pd(_mm256_load_pd(ri2 + 4), _mm256_load_pd(rj2 + 4)),
                       _mm256_sub_pd(_mm256_load_pd(ri3 + 4), _mm256_load_pd(rj3 + 4)), ux, uy, uz);
            // Periodic images: + (sx Lx, sy Ly), the shifts being -1, 0 or 1.
            std::int32_t sxk, syk;
            std::memcpy(&sxk, sx + b, 4);
            std::memcpy(&syk, sy + b, 4);
            dx = _mm256_add_pd(dx, _mm256_mul_pd(_mm256_cvtepi32_pd(_mm_cvtepi8_epi32(_mm_cvtsi32_si128(sxk))), vLx));
            dy = _mm256_add_pd(dy, _mm256_mul_pd(_mm256_cvtepi32_pd(_mm_cvtepi8_epi32(_mm_cvtsi32_si128(syk))), vLy));
            // The law, as LinearSpringDashpot::normal_force.
            const __m256d r2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
#if defined(__AVX512VL__)
            // 1/sqrt(r2) from the 14-bit estimate and two Newton steps (to about an ulp):
            // the divider (sqrt and div) was the bottleneck of this loop.
            __m256d inv_r = _mm256_rsqrt14_pd(r2);
            const __m256d half_r2 = _mm256_mul_pd(half, r2);
            inv_r = _mm256_mul_pd(inv_r, _mm256_fnmadd_pd(half_r2, _mm256_mul_pd(inv_r, inv_r), three_halves));
            inv_r = _mm256_mul_pd(inv_r, _mm256_fnmadd_pd(half_r2, _mm256_mul_pd(inv_r, inv_r), three_halves));
#else
            const __m256d inv_r = _mm256_div_pd(one, _mm256_sqrt_pd(r2));
#endif
            const __m256d overlap = _mm256_sub_pd(one, _mm256_mul_pd(r2, inv_r));
            const __m256d nx = _mm256_mul_pd(dx, inv_r), ny = _mm256_mul_pd(dy, inv_r), nz = _mm256_mul_pd(dz, inv_r);
            const __m256d vn =
                _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(ux, nx), _mm256_mul_pd(uy, ny)), _mm256_mul_pd(uz, nz));
            const __m256d h = _mm256_mul_pd(mhdt, vn);
            const __m256d ahead = _mm256_add_pd(overlap, h), behind = _mm256_sub_pd(overlap, h);
            const __m256d spring = _mm256_mul_pd(vk, _mm256_max_pd(overlap, zero));
            const __m256d dashpot = _mm256_mul_pd(vc, _mm256_sub_pd(_mm256_max_pd(ahead, zero), _mm256_max_pd(behind, zero)));
            const __m256d fn = _mm256_add_pd(spring, dashpot);
            vmax = _mm256_max_pd(vmax, overlap);
            const __m256d gx = _mm256_mul_pd(fn, nx), gy = _mm256_mul_pd(fn, ny), gz = _mm256_mul_pd(fn, nz);
            // Back to one x y z 0 record per pair.
            const __m256d a = _mm256_unpacklo_pd(gx, gy);    // x0 y0 x2 y2
            const __m256d c = _mm256_unpacklo_pd(gz, zero);  // z0 0 z2 0
            const __m256d bb = _mm256_unpackhi_pd(gx, gy);   // x1 y1 x3 y3
            const __m256d d = _mm256_unpackhi_pd(gz, zero);  // z1 0 z3 0
            const __m256d g0 = _mm256_permute2f128_pd(a, c, 0x20), g1 = _mm256_permute2f128_pd(bb, d, 0x20);
            const __m256d g2 = _mm256_permute2f128_pd(a, c, 0x31), g3 = _mm256_permute2f128_pd(bb, d, 0x31);
            _mm256_store_pd(&G[b].x, g0);
            _mm256_store_pd(&G[b + 1].x, g1);
            _mm256_store_pd(&G[b + 2].x, g2);
            _mm256_store_pd(&G[b + 3].x, g3);
        };
#if defined(__AVX512F__) && defined(__AVX512DQ__)
        // Eight pairs at a time in 512-bit registers, the same arithmetic lane by lane
        // (so the results are those of the 4-wide kernel): one 64-byte difference record
        // per pair, transposed with in-lane unpacks and 128-bit lane shuffles.
        {
            const __m512d zLx = _mm512_set1_pd(Lx), zLy = _mm512_set1_pd(Ly);
            const __m512d zone = _mm512_set1_pd(1.0), zzero = _mm512_setzero_pd();
            const __m512d zhalf = _mm512_set1_pd(0.5), zthree_halves = _mm512_set1_pd(1.5);
            const __m512d zmhdt = _mm512_set1_pd(-0.5 * law.dt), zk = _mm512_set1_pd(law.k);
            const __m512d zc = _mm512_set1_pd(law.c / law.dt);
            __m512d zmax = zzero;
            for (; k + 8 <= pairs; k += 8) {
                __m512d D[8];
                for (int q = 0; q < 8; ++q)
                    D[q] = _mm512_sub_pd(_mm512_load_pd(rec_at(pi[k + q])), _mm512_load_pd(rec_at(pj[k + q])));
                // a: x x z z ux ux uz uz of two pairs; b: y y 0 0 uy uy 0 0.
                const __m512d a0 = _mm512_unpacklo_pd(D[0], D[1]), b0 = _mm512_unpackhi_pd(D[0], D[1]);
                const __m512d a1 = _mm512_unpacklo_pd(D[2], D[3]), b1 = _mm512_unpackhi_pd(D[2], D[3]);
                const __m512d a2 = _mm512_unpacklo_pd(D[4], D[5]), b2 = _mm512_unpackhi_pd(D[4], D[5]);
                const __m512d a3 = _mm512_unpacklo_pd(D[6], D[7]), b3 = _mm512_unpackhi_pd(D[6], D[7]);
                constexpr int L02 = 0 | (2 << 2) | (0 << 4) | (2 << 6), L13 = 1 | (3 << 2) | (1 << 4) | (3 << 6);
                constexpr int L01 = 0 | (1 << 2) | (0 << 4) | (1 << 6), L23 = 2 | (3 << 2) | (2 << 4) | (3 << 6);
                const __m512d p01 = _mm512_shuffle_f64x2(a0, a1, L01), p23 = _mm512_shuffle_f64x2(a2, a3, L01);
                const __m512d v01 = _mm512_shuffle_f64x2(a0, a1, L23), v23 = _mm512_shuffle_f64x2(a2, a3, L23);
                const __m512d y01 = _mm512_shuffle_f64x2(b0, b1, L02), y23 = _mm512_shuffle_f64x2(b2, b3, L02);
                __m512d dx = _mm512_shuffle_f64x2(p01, p23, L02);
                const __m512d dz = _mm512_shuffle_f64x2(p01, p23, L13);
                const __m512d ux = _mm512_shuffle_f64x2(v01, v23, L02);
                const __m512d uz = _mm512_shuffle_f64x2(v01, v23, L13);
                __m512d dy = _mm512_shuffle_f64x2(y01, y23, L02);
                const __m512d uy = _mm512_shuffle_f64x2(y01, y23, L13);
                // Periodic images (s L is exact, so the fused form rounds as s L + d).
                const __m128i s8x = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(sx + k));
                const __m128i s8y = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(sy + k));
                dx = _mm512_fmadd_pd(_mm512_cvtepi32_pd(_mm256_cvtepi8_epi32(s8x)), zLx, dx);
                dy = _mm512_fmadd_pd(_mm512_cvtepi32_pd(_mm256_cvtepi8_epi32(s8y)), zLy, dy);
                const __m512d r2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
#if defined(__AVX512VL__)
                __m512d inv_r = _mm512_rsqrt14_pd(r2);
                const __m512d half_r2 = _mm512_mul_pd(zhalf, r2);
                inv_r = _mm512_mul_pd(inv_r, _mm512_fnmadd_pd(half_r2, _mm512_mul_pd(inv_r, inv_r), zthree_halves));
                inv_r = _mm512_mul_pd(inv_r, _mm512_fnmadd_pd(half_r2, _mm512_mul_pd(inv_r, inv_r), zthree_halves));
#else
                const __m512d inv_r = _mm512_div_pd(zone, _mm512_sqrt_pd(r2));
#endif
                const __m512d overlap = _mm512_sub_pd(zone, _mm512_mul_pd(r2, inv_r));
                const __m512d nx = _mm512_mul_pd(dx, inv_r), ny = _mm512_mul_pd(dy, inv_r), nz = _mm512_mul_pd(dz, inv_r);
                const __m512d vn = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(ux, nx), _mm512_mul_pd(uy, ny)), _mm512_mul_pd(uz, nz));
                const __m512d h = _mm512_mul_pd(zmhdt, vn);
                const __m512d ahead = _mm512_add_pd(overlap, h), behind = _mm512_sub_pd(overlap, h);
                const __m512d spring = _mm512_mul_pd(zk, _mm512_max_pd(overlap, zzero));
                const __m512d dashpot = _mm512_mul_pd(zc, _mm512_sub_pd(_mm512_max_pd(ahead, zzero), _mm512_max_pd(behind, zzero)));
                const __m512d fn = _mm512_add_pd(spring, dashpot);
                zmax = _mm512_max_pd(zmax, overlap);
                const __m512d gx = _mm512_mul_pd(fn, nx), gy = _mm512_mul_pd(fn, ny), gz = _mm512_mul_pd(fn, nz);
                // Back to x y z 0 records, two per register.
                const __m512d pe = _mm512_unpacklo_pd(gx, gy), po = _mm512_unpackhi_pd(gx, gy);    // x y of even / odd pairs
                const __m512d re = _mm512_unpacklo_pd(gz, zzero), ro = _mm512_unpackhi_pd(gz, zzero);  // z 0
                const __m512d lo_e = _mm512_shuffle_f64x2(pe, re, L01), lo_o = _mm512_shuffle_f64x2(po, ro, L01);
                const __m512d hi_e = _mm512_shuffle_f64x2(pe, re, L23), hi_o = _mm512_shuffle_f64x2(po, ro, L23);
                _mm512_storeu_pd(&G[k].x, _mm512_shuffle_f64x2(lo_e, lo_o, L02));
                _mm512_storeu_pd(&G[k + 2].x, _mm512_shuffle_f64x2(lo_e, lo_o, L13));
                _mm512_storeu_pd(&G[k + 4].x, _mm512_shuffle_f64x2(hi_e, hi_o, L02));
                _mm512_storeu_pd(&G[k + 6].x, _mm512_shuffle_f64x2(hi_e, hi_o, L13));
            }
            vmax = _mm256_max_pd(vmax, _mm256_max_pd(_mm512_castpd512_pd256(zmax), _mm512_extractf64x4_pd(zmax, 1)));
        }
#endif
        for (; k + 4 <= pairs; k += 4) block(k);
        alignas(32) double m[4];
        _mm256_store_pd(m, vmax);
        max_overlap = std::max(std::max(m[0], m[1]), std::max(m[2], m[3]));
    }
#endif
    for (; k < pairs; ++k) {
        const double* ri = rec_at(pi[k]);
        const double* rj = rec_at(pj[k]);
        const PairForce g = pair_force(law, ri[0] - rj[0] + sx[k] * Lx, ri[1] - rj[1] + sy[k] * Ly, ri[2] - rj[2],
                                       ri[4] - rj[4], ri[5] - rj[5], ri[6] - rj[6]);
        G[k] = {g.gx, g.gy, g.gz, 0.0};
        max_overlap = std::max(max_overlap, g.overlap);
    }
    // Newton pass, row by row: the row's sum in a register, each partner's update one
    // read-modify-write of its record. (Adding both ends in the pass above instead is
    // slower: consecutive read-modify-writes of the same record serialise.)
    const int* __restrict first = contact_first_.data();
    for (int i = 0; i < n; ++i) {
#if defined(__AVX2__)
        __m256d acc = _mm256_setzero_pd();
        for (int q = first[i]; q < first[i + 1]; ++q) {
            const __m256d g = _mm256_load_pd(&G[q].x);
            double* fj = force_at(pj[q]);
            acc = _mm256_add_pd(acc, g);
            _mm256_store_pd(fj, _mm256_sub_pd(_mm256_load_pd(fj), g));
        }
        _mm256_store_pd(&F[i].x, _mm256_add_pd(_mm256_load_pd(&F[i].x), acc));
#else
        double ax = 0.0, ay = 0.0, az = 0.0;
        for (int q = first[i]; q < first[i + 1]; ++q) {
            double* fj = force_at(pj[q]);
            ax += G[q].x; ay += G[q].y; az += G[q].z;
            fj[0] -= G[q].x; fj[1] -= G[q].y; fj[2] -= G[q].z;
        }
        F[i].x += ax; F[i].y += ay; F[i].z += az;
#endif
    }

    // Wall spheres: infinitely heavy for the contact, moving with their plane.
    auto walls = [&](const WallPairs& w, double wx0, double wz, double wvx, double wvz, double& Fx, double& Fz) {
        const LinearSpringDashpot wl = wall_law_;
        const double reach = 1.0 + 0.5 * scene_.dt * (speed_bound_ + std::hypot(wvx, wvz)), reach2 = reach * reach;
        const std::size_t m = w.particle.size();
        double sum_x = 0.0, sum_z = 0.0;
        for (std::size_t q = 0; q < m; ++q) {
            const int i = w.particle[q];
            const double dx = P[i].x - (w.x[q] + wx0), dy = P[i].y - w.y[q], dz = P[i].z - wz;
            const double r2 = dx * dx + dy * dy + dz * dz;
            if (r2 >= reach2) continue;
            const double inv_r = 1.0 / std::sqrt(r2);
            const double overlap = 1.0 - r2 * inv_r;
            const double nx = dx * inv_r, ny = dy * inv_r, nz = dz * inv_r;
            const double vn = (P[i].ux - wvx) * nx + P[i].uy * ny + (P[i].uz - wvz) * nz;
            const double fn = wl.normal_force(overlap, vn);
            F[i].x += fn * nx; F[i].y += fn * ny; F[i].z += fn * nz;
            sum_x -= fn * nx; sum_z -= fn * nz;  // reaction on the plane
            max_overlap = std::max(max_overlap, overlap);
        }
        Fx = sum_x;
        Fz = sum_z;
    };
    double unused = 0.0;
    walls(bottom_, 0.0, bottom_z_, 0.0, bottom_vz_, unused, Fz_bottom_);
    walls(top_, top_x_, top_z_, scene_.params.shear_speed, top_vz_predicted_, Fx_top_, Fz_top_);
    max_overlap_ = max_overlap;
    if constexpr (!Unpack) return;
    double* __restrict fx = fx_.data();
    double* __restrict fy = fy_.data();
    double* __restrict fz = fz_.data();
    for (int i = 0; i < n; ++i) {
        fx[i] = F[i].x;
        fy[i] = F[i].y;
        fz[i] = F[i].z;
    }
}

template <bool Gravity>
void System::run(std::int64_t steps, StepSums& sums) {
    const double dt = scene_.dt, half = 0.5 * dt, half_inv_m = half / scene_.mass;
    const double plane_weight = Gravity ? scene_.plane_mass * scene_.params.gravity : 0.0;
    const double half_inv_M = half / scene_.plane_mass;
    for (std::int64_t s = 0; s < steps; ++s) {
        // Kick and drift, tracking the largest displacement since the last build.
        double* __restrict x = x_.data();
        double* __restrict y = y_.data();
        double* __restrict z = z_.data();
        double* __restrict vx = vx_.data();
        double* __restrict vy = vy_.data();
        double* __restrict vz = vz_.data();
        const double* __restrict fx = fx_.data();
        const double* __restrict fy = fy_.data();
        const double* __restrict fz = fz_.data();
        const double* __restrict xr = x_ref_.data();
        const double* __restrict yr = y_ref_.data();
        const double* __restrict zr = z_ref_.data();
        const double* __restrict cxr = cx_ref_.data();
        const double* __restrict cyr = cy_ref_.data();
        const double* __restrict czr = cz_ref_.data();
        PairRecord* __restrict rec = rec_.data();
        double max_d2 = 0.0, max_c2 = 0.0, max_u2 = 0.0;
#pragma omp simd reduction(max : max_d2, max_c2, max_u2)
        for (int i = 0; i < n_; ++i) {
            vx[i] += half_inv_m * fx[i];
            vy[i] += half_inv_m * fy[i];
            vz[i] += half_inv_m * fz[i];
            // Predicted full-step velocity v(t + dt) ~ v(t + dt/2) + dt/2 F(t)/m, for the dashpot.
            const double upx = vx[i] + half_inv_m * fx[i];
            const double upy = vy[i] + half_inv_m * fy[i];
            const double upz = vz[i] + half_inv_m * fz[i];
            max_u2 = std::max(max_u2, upx * upx + upy * upy + upz * upz);
            x[i] += dt * vx[i];
            y[i] += dt * vy[i];
            z[i] += dt * vz[i];
            const double ex = x[i] - xr[i], ey = y[i] - yr[i], ez = z[i] - zr[i];
            max_d2 = std::max(max_d2, ex * ex + ey * ey + ez * ez);
            const double cx = x[i] - cxr[i], cy = y[i] - cyr[i], cz = z[i] - czr[i];
            max_c2 = std::max(max_c2, cx * cx + cy * cy + cz * cz);
            rec[i].x = x[i]; rec[i].y = y[i]; rec[i].z = z[i];
            rec[i].ux = upx; rec[i].uy = upy; rec[i].uz = upz;
        }
        if (!top_fixed_) {
            const double kick = half_inv_M * (Fz_top_ - scene_.load - plane_weight);
            top_vz_ += kick;
            top_vz_predicted_ = top_vz_ + kick;
            top_z_ += dt * top_vz_;
        }
        ++step_;
        update_planes();
        speed_bound_ = std::sqrt(max_u2);
        if (lists_stale(std::sqrt(max_d2))) rebuild_neighbours();  // and the contact list
        else if (2.0 * std::sqrt(max_c2) + dt * speed_bound_ >= contact_built_margin_) build_contacts();
        compute_forces<Gravity, false>();
        {
            // The final kick, unpacking the summed forces into fx_, fy_, fz_ on the way.
            double* __restrict vx2 = vx_.data();
            double* __restrict vy2 = vy_.data();
            double* __restrict vz2 = vz_.data();
            double* __restrict fx2 = fx_.data();
            double* __restrict fy2 = fy_.data();
            double* __restrict fz2 = fz_.data();
            const ForceRecord* __restrict F = force_.data();
#pragma omp simd
            for (int i = 0; i < n_; ++i) {
                const double gx = F[i].x, gy = F[i].y, gz = F[i].z;
                fx2[i] = gx; fy2[i] = gy; fz2[i] = gz;
                vx2[i] += half_inv_m * gx;
                vy2[i] += half_inv_m * gy;
                vz2[i] += half_inv_m * gz;
            }
        }
        if (!top_fixed_) top_vz_ += half_inv_M * (Fz_top_ - scene_.load - plane_weight);

        sums.steps += 1;
        sums.H += top_z_ - bottom_z_;
        sums.Fx_top += Fx_top_;
        sums.Fz_top += Fz_top_;
        sums.Fz_bottom += Fz_bottom_;
        sums.power += -Fz_bottom_ * bottom_vz_;
        sums.max_overlap = std::max(sums.max_overlap, max_overlap_);
    }
}

void System::advance(std::int64_t steps, StepSums& sums) {
    // The effects a scene calls for are chosen here, once, not per contact.
    if (scene_.params.gravity > 0.0) run<true>(steps, sums);
    else run<false>(steps, sums);
}

void System::advance(std::int64_t steps) {
    StepSums sums;
    advance(steps, sums);
}

SystemState System::save() {
    rebuild_neighbours();
    return {step_, x_, y_, z_, vx_, vy_, vz_, fx_, fy_, fz_, top_z_, top_vz_, Fx_top_, Fz_top_, Fz_bottom_, rebuilds_};
}

void System::restore(const SystemState& s) {
    if (static_cast<int>(s.x.size()) != n_) throw std::invalid_argument("checkpoint holds a different number of spheres");
    step_ = s.step;
    x_ = s.x; y_ = s.y; z_ = s.z; vx_ = s.vx; vy_ = s.vy; vz_ = s.vz; fx_ = s.fx; fy_ = s.fy; fz_ = s.fz;
    reset_dashpot_velocities();
    update_speed_bound();
    top_z_ = s.top_z;
    top_vz_ = s.top_vz;
    Fx_top_ = s.Fx_top; Fz_top_ = s.Fz_top; Fz_bottom_ = s.Fz_bottom;
    const double vt = scene_.params.shear_speed * time();
    top_wrap_ = scene_.Lx * std::floor(vt / scene_.Lx);
    update_planes();
    // The saved positions are wrapped and in cell order already: sorting them again
    // is the identity, so the lists come out as they were at save().
    permute(list_.sort_by_cell(x_, y_, z_, scene_.Lx, scene_.Ly, scene_.cutoff));
    build_lists();
    rebuilds_ = s.rebuilds;
}

double System::kinetic_energy() const {
    double sum = 0.0;
    for (int i = 0; i < n_; ++i) sum += vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i];
    return 0.5 * scene_.mass * sum;
}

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
    b += rec_.capacity() * sizeof(PairRecord) + (force_.capacity() + pair_force_.capacity()) * sizeof(ForceRecord);
    b += (contact_i_.capacity() + contact_j_.capacity()) * sizeof(std::uint32_t);
    b += contact_sx_.capacity() + contact_sy_.capacity() + contact_first_.capacity() * sizeof(int);
    b += (cx_ref_.capacity() + cy_ref_.capacity() + cz_ref_.capacity()) * sizeof(double);
    b += (bottom_.particle.capacity() + top_.particle.capacity()) * sizeof(int);
    b += (list_.first().capacity() + list_.partner().capacity()) * sizeof(int);
    b += list_.shift_x().capacity() + list_.shift_y().capacity();
    b += (static_cast<std::size_t>(list_.cells_x()) * list_.cells_y() * list_.cells_z() + 1 + 2 * n_) * sizeof(int);
    return b;
}

}  // namespace vibroshear
