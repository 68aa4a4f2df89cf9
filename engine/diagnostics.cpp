// System: whether the state is still physical (Health, docs/model.md §7) and the memory
// a system holds.
#include "engine/system.hpp"

#include <cmath>
#include <sstream>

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

Health System::health() const {
    Health h;
    h.H = planes_.top_z - planes_.bottom_z;
    h.max_overlap = max_overlap_;
    h.finite = std::isfinite(planes_.top_z) && std::isfinite(planes_.top_vz) && std::isfinite(Fx_top_) && std::isfinite(Fz_top_);
    for (int i = 0; i < n_; ++i) {
        const double s = x_[i] + y_[i] + z_[i] + vx_[i] + vy_[i] + vz_[i] + fx_[i] + fy_[i] + fz_[i];
        if (!std::isfinite(s)) h.finite = false;
        if (z_[i] < planes_.bottom_z || z_[i] > planes_.top_z) ++h.escaped;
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
    b += buffers_.bytes() + verlet_.bytes() + contact_.bytes() +
         (planes_.wall_x.capacity() + planes_.wall_y.capacity()) * sizeof(double);
    b += (bottom_.particle.capacity() + top_.particle.capacity()) * sizeof(int);
    b += (list_.first().capacity() + list_.partner().capacity()) * sizeof(int);
    b += list_.shift_x().capacity() + list_.shift_y().capacity();
    b += (static_cast<std::size_t>(list_.cells_x()) * list_.cells_y() * list_.cells_z() + 1 + 3 * n_) * sizeof(int);
    return b;
}

}  // namespace vibroshear
