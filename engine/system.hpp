// One DEM system of the study's scene (docs/model.md §1-§3): N flowing spheres between
// a vibrating bumpy plane (bottom, prescribed motion) and a shearing bumpy plane (top,
// a rigid body of mass Nw m moving at V along x and freely along z under the load
// p Lx Ly). Velocity Verlet; no I/O, no threads: one System per job, one job per thread.
//
// The class's members are defined by role, one file each:
//   system.cpp       start-up (both constructors), the dispersity sizes, the records
//   run.cpp          the hot loop: advance, run, kick-drift, the forces (the only file
//                    that includes the force kernels, pair_loop.hpp, frictional_avx512.hpp)
//   lists.cpp        the Verlet and contact lists' builds and their staleness check
//   histories.cpp    the frictional contacts' tangential histories across list builds
//   energy.cpp       the energy account and the energies, the momentum
//   checkpoint.cpp   save and restore
//   diagnostics.cpp  health and memory
// and by other types: the planes (planes.hpp), the random start (placement.cpp), the
// state types (state.hpp), the effects' dispatch (effects.hpp).
#pragma once

#include <cstdint>
#include <span>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "engine/contact_law.hpp"
#include "engine/contact_list.hpp"
#include "engine/effects.hpp"
#include "engine/history_map.hpp"
#include "engine/kernel_buffers.hpp"
#include "engine/neighbour_list.hpp"
#include "engine/planes.hpp"
#include "engine/records.hpp"
#include "engine/scene.hpp"
#include "engine/state.hpp"
#include "engine/wall_lattice.hpp"

namespace vibroshear {

class System {
public:
    // The study's start: N spheres at random without overlap (seed: scene.params.seed),
    // at rest, between the planes at the scene's initial height.
    explicit System(const Scene& scene);
    // Any start, for tests: the top plane at top_z; top_fixed holds it there (it still
    // moves along x at the shear speed).
    System(const Scene& scene, ParticleState initial, double top_z, bool top_fixed = false);

    // Runs `steps` time steps, adding every step's measurements to sums.
    void advance(std::int64_t steps, StepSums& sums);
    void advance(std::int64_t steps);

    // Rebuilds the neighbour lists now (also re-sorts particles spatially).
    void rebuild_neighbours();

    // The energy account (EnergyAccount): from this call on, every advance keeps it
    // (compiled in then, at a cost; off, the steps are those of a system without it),
    // starting from zero with the energies held now.
    void start_energy_account();
    bool energy_account_on() const { return energy_on_; }
    // Its sums since start_energy_account, with the energies held now as end values.
    EnergyAccount energy_account() const;

    // Checkpoints: save() returns the state as it is, without rebuilding or moving
    // anything (a run with saves is the same as one without); restore() rebuilds the
    // lists from the saved references, so they are the lists the saved system used.
    SystemState save() const;
    void restore(const SystemState& state);

    const Scene& scene() const { return scene_; }
    int size() const { return n_; }
    std::int64_t step() const { return step_; }
    double time() const { return static_cast<double>(step_) * scene_.dt; }
    double bottom_z() const { return planes_.bottom_z; }
    double top_z() const { return planes_.top_z; }
    double top_x() const { return planes_.top_x; }
    double top_vz() const { return planes_.top_vz; }
    double H() const { return planes_.top_z - planes_.bottom_z; }
    double Fx_top() const { return Fx_top_; }
    double Fz_top() const { return Fz_top_; }
    double Fz_bottom() const { return Fz_bottom_; }
    std::int64_t rebuilds() const { return rebuilds_; }
    double skin() const { return skin_; }  // the Verlet skin of the current lists (/ d)
    std::int64_t contact_builds() const { return contact_.builds; }  // contact-list builds (with and between rebuilds)
    std::size_t contacts() const { return contact_.size; }  // entries of the contact list now

    std::span<const double> x() const { return x_; }
    std::span<const double> y() const { return y_; }
    std::span<const double> z() const { return z_; }
    std::span<const double> vx() const { return vx_; }
    std::span<const double> vy() const { return vy_; }
    std::span<const double> vz() const { return vz_; }
    std::span<const double> fx() const { return fx_; }
    std::span<const double> fy() const { return fy_; }
    std::span<const double> fz() const { return fz_; }

    // Size dispersity: each sphere's diameter (empty without) and mass.
    std::span<const double> diameters() const { return diameter_; }
    double mass(int i) const { return dispersed_ ? mass_[i] : scene_.mass; }

    double kinetic_energy() const;   // of the flowing spheres' translation
    double rotational_energy() const;  // of their spins (zero without friction)
    double plane_kinetic_energy() const;  // of the shearing plane's z motion
    double elastic_energy() const;   // stored in every contact (pairs and walls)
    Eigen::Vector3d momentum() const;  // of the flowing spheres

    // Frictional spheres (scene.friction > 0).
    bool frictional() const { return friction_; }
    Eigen::Vector3d spin(int i) const;  // angular velocity of sphere i (zero without friction)
    // The tangential history of every contact now: key (tags a < b of two spheres,
    // a << 32 | b, with xi of a relative to b; or a sphere's tag << 32 | 2^31 + the wall
    // sphere's record, bottom plane's first), sorted by key.
    struct ContactHistory {
        std::uint64_t key;
        double x, y, z;
    };
    std::vector<ContactHistory> histories() const;
    Health health() const;

    // Introspection for tests: the lists as built.
    const NeighbourList& neighbours() const { return list_; }
    struct WallPairs {
        std::vector<int> particle;
        std::vector<double> x, y;  // wall sphere position (top: relative to top_x)
    };
    const WallPairs& bottom_pairs() const { return bottom_; }
    const WallPairs& top_pairs() const { return top_; }
    const WallLattice& lattice() const { return lattice_; }
    // Bytes of memory held by this system (its arrays and lists).
    std::size_t bytes() const;

private:
    // --- start-up and records (system.cpp) ---
    void start();
    void set_sizes();  // mass_ ... sizes_ from diameter_
    void pack_state();    // records from x_ ... fz_ (the dashpot velocities live only in rec_)
    void unpack_state();  // x_ ... fz_ from the records
    void reset_dashpot_velocities();  // rec_ dashpot velocities from vx_, vy_, vz_
    void set_reach_pads();  // the flowing spheres' records' reach pads from their dashpot velocities
    // The scene's effects (effects.hpp), for with_effects; energy: the energy account.
    Effects effects(bool energy) const {
        return {scene_.params.gravity > 0.0, energy, friction_, scene_.params.contact_law, dispersed_};
    }

    // --- the hot loop (run.cpp) ---
    template <bool Gravity, bool Energy, bool Friction, class Law, bool Dispersed>
    void run(std::int64_t steps, StepSums& sums);
    struct Drift {
        double max_c2, max_u2;
    };
    template <int Kicks, bool Gravity, bool Dispersed, bool Spins>
    Drift kick_drift();
    template <bool Dispersed>
    void kick();
    template <int Kicks, bool Dispersed>
    void spin_kick();  // the spins' half kicks (Kicks 1 or 2), the predicted spins, torques reset (Kicks 0: the last half kick alone)
    template <int Kicks, bool Dispersed>
    void spin_kick_one(int i, double h);  // sphere i's, h = dt / (2 I)
    // The forces of the current state, summed into force_ (unpack_state() copies them
    // into fx_, fy_, fz_). Started: the flowing spheres' slots hold their start value
    // already (kick_drift puts it there). Energy: also the dashpots' dissipation over
    // the step, returned (0 otherwise). Law: the normal law's type (LinearSpringDashpot
    // or HertzSpringDashpot), the scene's, chosen once per run as the other effects.
    template <bool Gravity, bool Started, bool Energy, bool Friction, class Law, bool Dispersed>
    double compute_forces();
    // Energy only, after compute_forces: what the dissipation it returned misses against
    // the motion velocity Verlet gives the step (run.cpp; docs/model.md §3.2), from the
    // forces the kernels summed into damping_ (set back to zero).
    template <bool Gravity, bool Friction, bool Dispersed>
    double dissipation_correction(double half_inv_M, double plane_weight);
    void compute_forces_now();  // compute_forces from scratch for this scene's effects, no energy account
    // The pair and wall instances of a law (a new law: its two members below, its branch here).
    template <class Law>
    std::pair<Law, Law> laws() const {
        if constexpr (std::is_same_v<Law, HertzSpringDashpot>) return {pair_hertz_, wall_hertz_};
        else return {pair_law_, wall_law_};
    }

    // --- the lists (lists.cpp) ---
    bool lists_stale(double max_displacement) const;
    double max_speed() const;                 // of the flowing spheres, from vx_, vy_, vz_
    void update_speed_bound();
    void choose_skin();
    void build_lists();  // from the current (wrapped, sorted) positions
    void build_from_references();  // the Verlet list and wall entries from x_ref_ ... top_x_ref_ and skin_
    void build_contacts();  // the contact list from the Verlet list and the current positions
    void build_contacts(double margin);  // the same with a given margin
    void permute(const std::vector<int>& order);

    // --- the contact histories (histories.cpp) ---
    // Histories across a Verlet build: keyed by tags before it, put back on the new
    // entries after it (a contact's history belongs to its two spheres, not to an entry).
    HistoryMap history_by_key() const;   // the live histories (updated at this step or the one before)
    void set_histories(const HistoryMap& by_key);
    std::uint64_t entry_key(std::size_t e, bool& swapped) const;  // of Verlet entry e

    // --- the energies (energy.cpp) ---
    template <class Law>
    double normal_elastic_energy() const;  // elastic_energy() with the scene's normal law

    Scene scene_;
    WallLattice lattice_;
    // The normal laws' pair and wall instances (laws<Law>() returns the scene's).
    LinearSpringDashpot pair_law_, wall_law_;
    HertzSpringDashpot pair_hertz_, wall_hertz_;
    int n_ = 0;
    bool top_fixed_ = false;
    std::int64_t step_ = 0;
    std::int64_t rebuilds_ = 0;

    // Two forms of the spheres' state. Outside run() the arrays x_ ... fz_ hold it (the
    // public view, the lists' builds, checkpoints, health). Inside run() the per-sphere
    // records below hold it, and the arrays are refreshed from them before every list
    // build and when run() returns: a step then touches about 200 bytes per sphere (the
    // records and the contact list), which keeps one system inside a core's L2 cache.
    std::vector<double> x_, y_, z_, vx_, vy_, vz_, fx_, fy_, fz_;
    std::vector<double> x_ref_, y_ref_, z_ref_;  // positions at the last Verlet build

    // Flowing spheres first, then the vibrating plane's wall spheres, then the shearing
    // plane's (n_ + 2 lattice_.size() records; see Planes::place_walls).
    std::vector<PairRecord> rec_;
    std::vector<Vec4> vel_;    // velocities
    std::vector<Vec4> force_;  // forces being summed (one load-add-store per pair end), as rec_ (no friction)
    // With friction the forces and torques being summed are one line per record instead
    // (force_torque_, one load-add-store of 64 bytes per contact's end); force_ is empty.
    Vec4& force_of(int i) { return friction_ ? force_torque_[i].f : force_[i]; }
    const Vec4& force_of(int i) const { return friction_ ? force_torque_[i].f : force_[i]; }
    // The same for loops compiled with or without friction: F(i) is record i's force slot.
    template <bool Friction>
    struct ForceSlots {
        Vec4* plain;
        ForceTorque* both;
        Vec4& operator()(int i) const {
            if constexpr (Friction) return both[i].f;
            else return plain[i];
        }
    };
    template <bool Friction>
    ForceSlots<Friction> force_slots() { return {force_.data(), force_torque_.data()}; }
    std::vector<Vec4> cref_;   // positions at the contact list's build

    // The contact list (engine/contact_list.hpp) below the Verlet entries; see
    // build_contacts for why it is exact.
    // In d. Measured on the dense state (bench): 0.0125-0.02 about equal, 0.015 best;
    // smaller rebuilds too often, larger keeps too many pairs.
    static constexpr double contact_margin = 0.015;
    VerletEntries verlet_;     // the entries of the last Verlet build
    ContactList contact_;      // the entries the force passes run over
    double contact_offset_ = 0;  // largest distance of cref_ from x_ref_ (see run())
    PairBuffers buffers_;      // the pair loop's chunk buffers
#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
    FrictionBuffers friction_buffers_;  // the frictional pair loop's (engine/frictional_avx512.hpp)
#endif

    // Frictional spheres only (scene.friction > 0); empty otherwise.
    bool friction_ = false;
    TangentialSpring pair_tangential_, wall_tangential_;
    std::vector<int> tag_;       // each sphere's index at the start (follows the re-sorts)
    std::vector<Spin> spin_;     // per record: the spin of the last drift and the predicted one (walls zero)
    std::vector<ForceTorque> force_torque_;  // forces and torques being summed, per record
    std::vector<Vec4> history_;  // per Verlet entry: xi, and in the pad the step of its last update

    // Size dispersity only (scene.params.dispersity > 0); empty otherwise. Each flowing
    // sphere's diameter (follows the re-sorts), mass m_i = pi/6 d_i^3, and what the kicks
    // use of them; per record (walls: d, infinitely heavy) the radius and inverse mass the
    // pair loop reads (sizes_), refreshed by pack_state.
    bool dispersed_ = false;
    std::vector<double> diameter_, mass_;
    std::vector<double> half_kick_;       // dt / (2 m_i)
    std::vector<double> half_spin_kick_;  // dt / (2 I_i), I_i = m_i d_i^2 / 10 (friction)
    std::vector<double> record_radius_, record_inv_mass_;
    PairSizes sizes_;

    Planes planes_;           // both planes' motion and their wall spheres (engine/planes.hpp)
    double Fx_top_ = 0, Fz_top_ = 0, Fz_bottom_ = 0, max_overlap_ = 0;
    double skin_ = 0;         // the Verlet skin of the current lists (see choose_skin)
    bool energy_on_ = false;  // the energy account is kept (start_energy_account)
    EnergyAccount energy_;    // its sums (the end values filled by energy_account())
    double speed_bound_ = 0;  // largest speed of a flowing sphere at this step (bounds the dashpot's reach)
    double bottom_z_ref_ = 0, top_z_ref_ = 0, top_x_ref_ = 0;  // the planes at the last build

    NeighbourList list_;
    WallPairs bottom_, top_;
    std::vector<WallSite> sites_;  // scratch
    std::vector<double> scratch_;
    std::vector<Vec4> damping_;  // Energy only: per record, the forces whose work the dissipation counts (run.cpp)
};

}  // namespace vibroshear
