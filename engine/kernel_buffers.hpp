// What the force kernels (engine/pair_loop.hpp, engine/frictional_avx512.hpp) keep
// between calls or read besides the records: their chunk buffers and the spheres' sizes.
// Data only, so that a System (engine/system.hpp) holds them without the kernels' code.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/records.hpp"

namespace vibroshear {

// The entries of a chunk between its passes, reused every chunk so they stay in L1.
struct PairBuffers {
    static constexpr std::size_t force_chunk = 256;
    // The nonzero pair forces of a chunk, between the force pass and the Newton pass.
    struct KeptForces {
        std::vector<double> gx, gy, gz;   // force on the entry's first sphere
        std::vector<std::uint32_t> i, j;  // the entry's offsets
        // Energy only (empty otherwise): the dashpot's part of that force.
        std::vector<double> dx, dy, dz;
        explicit KeptForces(std::size_t n) : gx(n), gy(n), gz(n), i(n), j(n) {}
        void keep_dashpots() {
            if (dx.size() != gx.size()) dx.assign(gx.size(), 0.0), dy.assign(gx.size(), 0.0), dz.assign(gx.size(), 0.0);
        }
    };
    // The entries within reach of a force now, between the reach pass and the force
    // pass: their ends' offsets and position differences.
    struct InReach {
        std::vector<double> dx, dy, dz;
        std::vector<std::uint32_t> i, j;
        explicit InReach(std::size_t n) : dx(n), dy(n), dz(n), i(n), j(n) {}
    };
    KeptForces kept{force_chunk + 8};  // + 8: the last block's full-width stores
    InReach reach{force_chunk + 8};
    std::size_t bytes() const {
        return (kept.gx.capacity() * 3 + kept.dx.capacity() * 3 + reach.dx.capacity() * 3) * sizeof(double) +
               (kept.i.capacity() * 2 + reach.i.capacity() * 2) * sizeof(std::uint32_t);
    }
};

// Sizes of the spheres, for scenes with size dispersity (SceneParams::dispersity): per
// record (offset o names record o / 32) its radius and inverse mass (0 for a wall sphere,
// infinitely heavy for the contact), and the dashpots per sqrt(m_eff): each pair's are
// c_unit sqrt(m_eff) and ct_unit sqrt(m_eff), m_eff = 1 / (1/m_i + 1/m_j), so that
// every contact has restitution e_n.
struct PairSizes {
    const double* radius = nullptr;
    const double* inv_mass = nullptr;
    double c_unit = 0, ct_unit = 0;
    double contact(std::uint32_t oi, std::uint32_t oj) const { return radius[oi >> 5] + radius[oj >> 5]; }
    double sqrt_m_eff(std::uint32_t oi, std::uint32_t oj) const {
        return std::sqrt(1.0 / (inv_mass[oi >> 5] + inv_mass[oj >> 5]));
    }
};

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
// The chunk buffers of the frictional loop, reused every chunk so they stay in L1.
// 256 entries a chunk (measured on the frictional dense state, 4 alternated rounds:
// 20.4-20.9 ns, against 20.7-21.1 for 192, 20.6-21.3 for 384, 20.7-22.5 for 128 and
// 23.7-25.2 for 64).
struct FrictionBuffers {
    static constexpr std::size_t chunk = 256;
    std::vector<double> dx, dy, dz;          // in reach: position differences
    std::vector<std::uint32_t> i, j, src;    // in reach: ends, and the entry's history slot
    // Of each entry in reach, as the lines it is added to: the force on i and the torque
    // on each end (zero for an entry that does not touch).
    std::vector<ForceTorque> sums;
    // The touching entries, packed by the normal pass for the tangential one: the unit
    // normal, the dashpot velocities' difference and the normal force.
    struct alignas(64) Line {
        double v[8];
    };
    static constexpr int normal_arrays = 7;
    std::vector<Line> normal;  // normal_arrays arrays of chunk / 8 + 1 lines
    // Between the tangential pass's loops: each touching entry's stretch (turned, then
    // stretched over the step; then, for the fourth loop, the tangential force), the
    // contact point's tangential velocity, the stretch's squared length before the step
    // (Energy), and per register which entries have a live history.
    static constexpr int stretch_arrays = 7;
    std::vector<Line> stretch;
    std::vector<std::uint8_t> live = std::vector<std::uint8_t>(chunk / 8 + 1);  // per register of touching entries
    double* stretch_array(int a) { return stretch[static_cast<std::size_t>(a) * (chunk / 8 + 1)].v; }
    std::vector<std::uint32_t> ti, tj, ts, tp;  // and their ends, history slots and places in reach (force)
    std::vector<std::uint32_t> acting;          // the places in reach of the entries with a force (Newton pass)
    // Energy only (empty otherwise): the touching entries' spring forces, packed as the
    // normal arrays, and each entry's force less its spring's, in its place as sums.
    std::vector<Line> springs;
    std::vector<Vec4> damping;
    void keep_damping() {
        if (damping.size() != sums.size()) springs.assign(chunk / 8 + 1, Line{}), damping.assign(sums.size(), Vec4{});
    }
    double* normal_array(int a) { return normal[static_cast<std::size_t>(a) * (chunk / 8 + 1)].v; }
    FrictionBuffers()
        : dx(chunk + 8), dy(chunk + 8), dz(chunk + 8), i(chunk + 8), j(chunk + 8), src(chunk + 8), sums(chunk + 8),
          normal(normal_arrays * (chunk / 8 + 1)), stretch(stretch_arrays * (chunk / 8 + 1)), ti(chunk + 8), tj(chunk + 8),
          ts(chunk + 8), tp(chunk + 8), acting(chunk + 8) {}
    std::size_t bytes() const {
        return (3 * (chunk + 8)) * sizeof(double) + 3 * (chunk + 8) * sizeof(std::uint32_t) + sums.size() * sizeof(ForceTorque) +
               (normal.size() + stretch.size() + springs.size()) * sizeof(Line) + damping.size() * sizeof(Vec4) + live.size() +
               5 * ti.size() * sizeof(std::uint32_t);
    }
};
#endif

}  // namespace vibroshear
