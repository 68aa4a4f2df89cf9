#include "engine/system.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "engine/random.hpp"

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
    update_planes();
    ux_ = vx_; uy_ = vy_; uz_ = vz_;
    top_vz_predicted_ = top_vz_;
    update_speed_bound();
    rebuild_neighbours();
    if (scene_.params.gravity > 0) compute_forces<true>();
    else compute_forces<false>();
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
    update_planes();
    ux_ = vx_; uy_ = vy_; uz_ = vz_;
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

void System::permute(const std::vector<int>& order) {
    auto& tmp = scratch_;
    tmp.resize(n_);
    for (auto* v : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &fx_, &fy_, &fz_, &ux_, &uy_, &uz_}) {
        for (int k = 0; k < n_; ++k) tmp[k] = (*v)[order[k]];
        v->swap(tmp);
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
    x_ref_ = x_; y_ref_ = y_; z_ref_ = z_;
    bottom_z_ref_ = bottom_z_;
    top_z_ref_ = top_z_;
    top_x_ref_ = top_x_;
    ++rebuilds_;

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

template <bool Gravity>
void System::compute_forces() {
    const int n = n_;
    double* __restrict fx = fx_.data();
    double* __restrict fy = fy_.data();
    double* __restrict fz = fz_.data();
    const double* __restrict x = x_.data();
    const double* __restrict y = y_.data();
    const double* __restrict z = z_.data();
    const double* __restrict vx = ux_.data();
    const double* __restrict vy = uy_.data();
    const double* __restrict vz = uz_.data();
    const double weight = Gravity ? -scene_.mass * scene_.params.gravity : 0.0;
    for (int i = 0; i < n; ++i) {
        fx[i] = 0.0;
        fy[i] = 0.0;
        fz[i] = weight;
    }
    double max_overlap = 0.0;
    const double Lx = scene_.Lx, Ly = scene_.Ly;
    const LinearSpringDashpot law = pair_law_;
    // Pairs of flowing spheres, in two passes over the half list. The first computes
    // every listed pair's force, branch-free (zero for a pair out of reach: see
    // contact_law.hpp), in a loop the compiler vectorises with gathers; the second
    // adds each force to both spheres (Newton's third law), a cheap scalar pass.
    const std::size_t pairs = list_.pairs();
    pair_fx_.resize(pairs);
    pair_fy_.resize(pairs);
    pair_fz_.resize(pairs);
    double* __restrict gx = pair_fx_.data();
    double* __restrict gy = pair_fy_.data();
    double* __restrict gz = pair_fz_.data();
    const int* __restrict owner = list_.owner().data();
    const int* __restrict partner = list_.partner().data();
    const std::int8_t* __restrict sx = list_.shift_x().data();
    const std::int8_t* __restrict sy = list_.shift_y().data();
#pragma omp simd reduction(max : max_overlap)
    for (std::size_t k = 0; k < pairs; ++k) {
        const int i = owner[k], j = partner[k];
        const double dx = x[i] - x[j] + sx[k] * Lx;
        const double dy = y[i] - y[j] + sy[k] * Ly;
        const double dz = z[i] - z[j];
        const double r2 = dx * dx + dy * dy + dz * dz;
        const double inv_r = 1.0 / std::sqrt(r2);
        const double overlap = 1.0 - r2 * inv_r;
        const double nx = dx * inv_r, ny = dy * inv_r, nz = dz * inv_r;
        const double vn = (vx[i] - vx[j]) * nx + (vy[i] - vy[j]) * ny + (vz[i] - vz[j]) * nz;
        const double fn = law.normal_force(overlap, vn);
        gx[k] = fn * nx;
        gy[k] = fn * ny;
        gz[k] = fn * nz;
        max_overlap = std::max(max_overlap, overlap);
    }
    const int* __restrict first = list_.first().data();
    for (int i = 0; i < n; ++i) {
        double fxi = 0.0, fyi = 0.0, fzi = 0.0;
        for (int k = first[i]; k < first[i + 1]; ++k) {
            const int j = partner[k];
            fxi += gx[k]; fyi += gy[k]; fzi += gz[k];
            fx[j] -= gx[k]; fy[j] -= gy[k]; fz[j] -= gz[k];
        }
        fx[i] += fxi; fy[i] += fyi; fz[i] += fzi;
    }

    // Wall spheres: infinitely heavy for the contact, moving with their plane.
    auto walls = [&](const WallPairs& w, double wx0, double wz, double wvx, double wvz, double& Fx, double& Fz) {
        const LinearSpringDashpot wl = wall_law_;
        const double reach = 1.0 + 0.5 * scene_.dt * (speed_bound_ + std::hypot(wvx, wvz)), reach2 = reach * reach;
        const std::size_t m = w.particle.size();
        double sum_x = 0.0, sum_z = 0.0;
        for (std::size_t k = 0; k < m; ++k) {
            const int i = w.particle[k];
            const double dx = x[i] - (w.x[k] + wx0), dy = y[i] - w.y[k], dz = z[i] - wz;
            const double r2 = dx * dx + dy * dy + dz * dz;
            if (r2 >= reach2) continue;
            const double inv_r = 1.0 / std::sqrt(r2);
            const double overlap = 1.0 - r2 * inv_r;
            const double nx = dx * inv_r, ny = dy * inv_r, nz = dz * inv_r;
            const double vn = (vx[i] - wvx) * nx + vy[i] * ny + (vz[i] - wvz) * nz;
            const double fn = wl.normal_force(overlap, vn);
            fx[i] += fn * nx; fy[i] += fn * ny; fz[i] += fn * nz;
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
        double* __restrict upx = ux_.data();
        double* __restrict upy = uy_.data();
        double* __restrict upz = uz_.data();
        double max_d2 = 0.0, max_u2 = 0.0;
#pragma omp simd reduction(max : max_d2, max_u2)
        for (int i = 0; i < n_; ++i) {
            vx[i] += half_inv_m * fx[i];
            vy[i] += half_inv_m * fy[i];
            vz[i] += half_inv_m * fz[i];
            // Predicted full-step velocity v(t + dt) ~ v(t + dt/2) + dt/2 F(t)/m, for the dashpot.
            upx[i] = vx[i] + half_inv_m * fx[i];
            upy[i] = vy[i] + half_inv_m * fy[i];
            upz[i] = vz[i] + half_inv_m * fz[i];
            max_u2 = std::max(max_u2, upx[i] * upx[i] + upy[i] * upy[i] + upz[i] * upz[i]);
            x[i] += dt * vx[i];
            y[i] += dt * vy[i];
            z[i] += dt * vz[i];
            const double ex = x[i] - xr[i], ey = y[i] - yr[i], ez = z[i] - zr[i];
            max_d2 = std::max(max_d2, ex * ex + ey * ey + ez * ez);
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
        if (lists_stale(std::sqrt(max_d2))) rebuild_neighbours();
        compute_forces<Gravity>();
        {
            double* __restrict vx2 = vx_.data();
            double* __restrict vy2 = vy_.data();
            double* __restrict vz2 = vz_.data();
            const double* __restrict fx2 = fx_.data();
            const double* __restrict fy2 = fy_.data();
            const double* __restrict fz2 = fz_.data();
#pragma omp simd
            for (int i = 0; i < n_; ++i) {
                vx2[i] += half_inv_m * fx2[i];
                vy2[i] += half_inv_m * fy2[i];
                vz2[i] += half_inv_m * fz2[i];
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
    ux_ = vx_; uy_ = vy_; uz_ = vz_;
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
    for (const auto* v : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &fx_, &fy_, &fz_, &x_ref_, &y_ref_, &z_ref_, &ux_, &uy_, &uz_, &scratch_,
                          &bottom_.x, &bottom_.y, &top_.x, &top_.y})
        b += v->capacity() * sizeof(double);
    b += (bottom_.particle.capacity() + top_.particle.capacity()) * sizeof(int);
    b += (list_.first().capacity() + list_.partner().capacity()) * sizeof(int);
    b += list_.shift_x().capacity() + list_.shift_y().capacity();
    b += (static_cast<std::size_t>(list_.cells_x()) * list_.cells_y() * list_.cells_z() + 1 + 2 * n_) * sizeof(int);
    return b;
}

}  // namespace vibroshear
