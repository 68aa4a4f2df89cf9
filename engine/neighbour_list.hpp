// Neighbour finding for a layer that may be dense (about 12 d tall) or a gas
// hundreds of d tall: a cell list over the particles' actual z extent, a half
// Verlet list with the periodic image of each pair resolved at build time, and the
// spatial order (particles sorted by cell) that keeps neighbours close in memory.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace vibroshear {

class NeighbourList {
public:
    // Bins the particles into cells of at least `cutoff` (periodic in x and y with
    // periods Lx, Ly; positions must lie in [0, Lx) x [0, Ly)) and returns the
    // permutation that sorts them by cell: new index k holds old particle order[k].
    // The caller permutes its particle arrays, then calls build().
    const std::vector<int>& sort_by_cell(std::span<const double> x, std::span<const double> y,
                                         std::span<const double> z, double Lx, double Ly, double cutoff);

    // Builds the half list from positions already in the order sort_by_cell returned:
    // every pair closer than cutoff appears once, in the row of one of its two particles, with the shift
    // (sx, sy) in {-1, 0, 1} such that r_i - r_j + (sx Lx, sy Ly) is the nearest image.
    void build(std::span<const double> x, std::span<const double> y, std::span<const double> z);

    int rows() const { return static_cast<int>(first_.size()) - 1; }
    std::size_t pairs() const { return partner_.size(); }
    // Row i holds the entries first()[i] .. first()[i + 1] - 1.
    const std::vector<int>& first() const { return first_; }
    const std::vector<int>& partner() const { return partner_; }
    const std::vector<std::int8_t>& shift_x() const { return shift_x_; }
    const std::vector<std::int8_t>& shift_y() const { return shift_y_; }

    int cells_x() const { return ncx_; }
    int cells_y() const { return ncy_; }
    int cells_z() const { return ncz_; }

private:
    int cell_index(double x, double y, double z) const;

    double Lx_ = 0, Ly_ = 0, cutoff_ = 0;
    int ncx_ = 0, ncy_ = 0, ncz_ = 0;
    double inv_cx_ = 0, inv_cy_ = 0, inv_cz_ = 0, zmin_ = 0;
    std::vector<int> cell_start_;  // particles of cell c: cell_start_[c] .. cell_start_[c + 1] - 1 (after sorting)
    std::vector<int> cell_of_;     // scratch: cell of each particle before sorting
    std::vector<int> order_;       // the sorting permutation
    std::vector<int> sorted_cell_; // cell of each particle after sorting
    std::vector<int> first_;
    std::vector<int> partner_;
    std::vector<std::int8_t> shift_x_, shift_y_;
};

}  // namespace vibroshear
