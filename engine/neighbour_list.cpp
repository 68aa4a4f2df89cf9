#include "engine/neighbour_list.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vibroshear {

int NeighbourList::cell_index(double x, double y, double z) const {
    const int cx = std::clamp(static_cast<int>(x * inv_cx_), 0, ncx_ - 1);
    const int cy = std::clamp(static_cast<int>(y * inv_cy_), 0, ncy_ - 1);
    const int cz = std::clamp(static_cast<int>((z - zmin_) * inv_cz_), 0, ncz_ - 1);
    return (cz * ncy_ + cy) * ncx_ + cx;
}

const std::vector<int>& NeighbourList::sort_by_cell(std::span<const double> x, std::span<const double> y,
                                                    std::span<const double> z, double Lx, double Ly,
                                                    double cutoff) {
    const auto n = static_cast<int>(x.size());
    Lx_ = Lx;
    Ly_ = Ly;
    cutoff_ = cutoff;
    ncx_ = static_cast<int>(Lx / cutoff);
    ncy_ = static_cast<int>(Ly / cutoff);
    if (ncx_ < 3 || ncy_ < 3) throw std::invalid_argument("neighbour list: the box needs three cells across x and y");
    double zmin = 0, zmax = 0;
    if (n > 0) {
        const auto [lo, hi] = std::minmax_element(z.begin(), z.end());
        zmin = *lo;
        zmax = *hi;
    }
    zmin_ = zmin;
    // Cells along z cover the particles' actual extent (a dense layer or a tall gas),
    // at least cutoff tall up to 64 cells per particle (a gas of 3150 spheres 700 d
    // tall; the build visits particles, not cells, so empty cells cost only their 4
    // bytes), so that a blown-up system cannot exhaust memory. (At 8 cells per particle
    // a vibrated gas 400 d tall had 5 d tall cells, and the build took 2/3 of the time.)
    const double layers = std::min((zmax - zmin) / cutoff, 64.0 * n / (ncx_ * ncy_) + 1.0);
    ncz_ = std::max(1, static_cast<int>(std::isfinite(layers) ? layers : 1.0));
    inv_cx_ = ncx_ / Lx;
    inv_cy_ = ncy_ / Ly;
    inv_cz_ = std::isfinite(zmax - zmin) ? ncz_ / std::max(zmax - zmin, cutoff) : 0.0;
    const int ncells = ncx_ * ncy_ * ncz_;

    // Counting sort by cell: stable, so equal inputs give equal orders.
    cell_of_.resize(n);
    cell_start_.assign(ncells + 1, 0);
    for (int i = 0; i < n; ++i) {
        cell_of_[i] = cell_index(x[i], y[i], z[i]);
        ++cell_start_[cell_of_[i] + 1];
    }
    for (int c = 0; c < ncells; ++c) cell_start_[c + 1] += cell_start_[c];
    order_.resize(n);
    std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (int i = 0; i < n; ++i) order_[fill[cell_of_[i]]++] = i;
    sorted_cell_.resize(n);
    for (int k = 0; k < n; ++k) sorted_cell_[k] = cell_of_[order_[k]];
    return order_;
}

void NeighbourList::build(std::span<const double> x, std::span<const double> y, std::span<const double> z) {
    const auto n = static_cast<int>(x.size());
    const double rc2 = cutoff_ * cutoff_;
    first_.resize(n + 1);
    // Filled branch-free (every candidate written, the count advanced for those within
    // the cutoff: which ones are is unpredictable), so the arrays are kept at least one
    // particle's worth of candidates (14 cells of the fullest) beyond the count.
    int fullest = 0;
    for (std::size_t c = 0; c + 1 < cell_start_.size(); ++c) fullest = std::max(fullest, cell_start_[c + 1] - cell_start_[c]);
    const std::size_t room = 14 * static_cast<std::size_t>(fullest) + 1;
    std::size_t count = 0;
    auto make_room = [&]() {
        if (count + room <= partner_.size()) return;
        const std::size_t size = std::max(2 * partner_.size(), count + room);
        partner_.resize(size);
        shift_x_.resize(size);
        shift_y_.resize(size);
    };

    // The 13 "forward" neighbour cells and the cell itself (j > i there), so that each
    // pair is listed once: the rest of the own cell and the next cell along x, the three
    // cells of the next row (y + 1), and the nine cells of the layer above (z + 1).
    // Cells along x are consecutive in memory, and so are their particles: each row of
    // cells is one range of candidates (two where it crosses the periodic x boundary),
    // so a particle has 5 to 7 candidate loops instead of 14 (each loop's end is a
    // mispredicted branch: this halved the build).
    // Particle by particle (in cell order, as sorted), so empty cells cost nothing.
    for (int i = 0; i < n; ++i) {
        const int c = sorted_cell_[i];
        const int cx = c % ncx_, cy = (c / ncx_) % ncy_, cz = c / (ncx_ * ncy_);
        first_[i] = static_cast<int>(count);
        make_room();
        int* __restrict partner = partner_.data();
        std::int8_t* __restrict shift_x = shift_x_.data();
        std::int8_t* __restrict shift_y = shift_y_.data();
        const double xi = x[i], yi = y[i], zi = z[i];
        // Candidates j in [from, to) seen with shifts (sx, sy).
        auto consider = [&](int from, int to, int sx, int sy) __attribute__((always_inline)) {
            const double sxL = sx * Lx_, syL = sy * Ly_;
            for (int j = from; j < to; ++j) {
                const double dx = xi - x[j] + sxL;
                const double dy = yi - y[j] + syL;
                const double dz = zi - z[j];
                partner[count] = j;
                shift_x[count] = static_cast<std::int8_t>(sx);
                shift_y[count] = static_cast<std::int8_t>(sy);
                count += (dx * dx + dy * dy + dz * dz < rc2) ? 1 : 0;
            }
        };
        // Cells lo_x .. hi_x (unwrapped, within -1 .. ncx) of row (ny, nz), shift sy.
        auto row = [&](int lo_x, int hi_x, int ny, int nz, int sy) __attribute__((always_inline)) {
            const int base = (nz * ncy_ + ny) * ncx_;
            if (lo_x < 0) {  // the cell across the boundary at x = 0 first (as dx = -1)
                consider(cell_start_[base + ncx_ - 1], cell_start_[base + ncx_], 1, sy);
                lo_x = 0;
            }
            const bool wraps = hi_x >= ncx_;
            const int hi = wraps ? ncx_ - 1 : hi_x;
            if (lo_x <= hi) consider(cell_start_[base + lo_x], cell_start_[base + hi + 1], 0, sy);
            if (wraps) consider(cell_start_[base], cell_start_[base + 1], -1, sy);
        };
        // The own cell after i, then the next cell along x.
        consider(i + 1, cell_start_[c + 1], 0, 0);
        row(cx + 1, cx + 1, cy, cz, 0);
        // The next row, with the periodic image in y.
        {
            int ny = cy + 1, sy = 0;
            if (ny >= ncy_) { ny -= ncy_; sy = -1; }
            row(cx - 1, cx + 1, ny, cz, sy);
        }
        // The layer above.
        if (cz + 1 < ncz_)
            for (int dy = -1; dy <= 1; ++dy) {
                int ny = cy + dy, sy = 0;
                if (ny < 0) { ny += ncy_; sy = 1; }
                else if (ny >= ncy_) { ny -= ncy_; sy = -1; }
                row(cx - 1, cx + 1, ny, cz + 1, sy);
            }
    }
    first_[n] = static_cast<int>(count);
    partner_.resize(count);
    shift_x_.resize(count);
    shift_y_.resize(count);
}

}  // namespace vibroshear
