// System: the energy account (EnergyAccount, engine/state.hpp) and the energies it is
// made of, and the momentum. The hot loop (engine/run.cpp) sums the works and the
// dissipation over each run that keeps the account; these are its ends.
#include "engine/system.hpp"

#include <cmath>
#include <span>

namespace vibroshear {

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

double System::plane_kinetic_energy() const { return 0.5 * scene_.plane_mass * planes_.top_vz * planes_.top_vz; }

// Elastic energy of the normal contacts with the scene's law (a template, so that each
// law's sum is the loop of that law alone), then of the tangential springs.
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
    walls(bottom_, 0.0, planes_.bottom_z);
    walls(top_, planes_.top_x, planes_.top_z);
    // The tangential springs (the same k_t against flowing and wall spheres).
    for (const ContactHistory& h : histories()) e += pair_tangential_.elastic_energy({h.x, h.y, h.z});
    return e;
}

double System::elastic_energy() const {
    return with_law(scene_.params.contact_law, [&]<class Law>() { return normal_elastic_energy<Law>(); });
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

}  // namespace vibroshear
