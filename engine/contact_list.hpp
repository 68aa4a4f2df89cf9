// The two lists the force passes run over, below the cell list (engine/neighbour_list.hpp):
//  - VerletEntries: every entry of one Verlet build in flat form, the half list's pairs of
//    flowing spheres (closer than d + skin at the build) and the wall entries (a flowing
//    sphere against a wall sphere's record);
//  - ContactList: the entries of those that can come within reach of a force before its
//    next build, the pairs closer than d + margin at its build (in the half list's
//    order), then every wall entry.
// Entries name their two ends by record offsets (32 i, engine/records.hpp) with the
// periodic shift that selects the image.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/neighbour_list.hpp"
#include "engine/records.hpp"

namespace vibroshear {

struct VerletEntries {
    std::vector<std::uint32_t> pair_i, pair_j;   // the half list, in its order
    std::vector<std::int8_t> pair_sx, pair_sy;
    std::vector<std::uint32_t> wall_i, wall_j;   // sphere against wall-sphere record
    std::vector<std::int8_t> wall_sx, wall_sy;
    std::size_t pairs() const { return pair_i.size(); }
    std::size_t walls() const { return wall_i.size(); }
    std::size_t size() const { return pairs() + walls(); }  // entry e: pair e, or wall entry e - pairs()
    // The pairs from a half list built over n spheres (the walls are added by the caller).
    void set_pairs(const NeighbourList& list, int n);
    void clear_walls();
    void add_wall(std::uint32_t sphere, std::uint32_t record, std::int8_t sx, std::int8_t sy);
    std::size_t bytes() const;
};

struct ContactList {
    std::vector<std::uint32_t> i, j;     // the entries' ends (record offsets)
    std::vector<std::int8_t> sx, sy;     // their periodic shifts
    // Which Verlet entry each came from (kept only when asked: the key of per-contact
    // history between Verlet builds).
    std::vector<std::uint32_t> source;
    std::size_t wall_begin = 0;          // the entries from here on are wall entries
    std::size_t size = 0;                // entries in use (the arrays are sized for every Verlet entry)
    double margin = 0;                   // the margin of the last build
    std::int64_t builds = 0;

    // The entries of `verlet` whose pairs are closer than contact + margin in the records'
    // positions (contact: the largest contact distance of a pair, d without dispersity),
    // then every wall entry; with_sources: also `source`. A pure function of the records'
    // positions, the Verlet entries, the margin and the contact distance.
    void build(const VerletEntries& verlet, const PairRecord* records, double Lx, double Ly, double margin,
               bool with_sources, double contact = 1.0);
    std::size_t bytes() const;
};

}  // namespace vibroshear
