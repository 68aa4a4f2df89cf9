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
    // Cells along z cover the particles' actual extent (a dense layer or a tall gas);
    // at most about 8 cells per particle, so a blown-up system cannot exhaust memory.
    const double layers = std::min((zmax - zmin) / cutoff, 8.0 * n / (ncx_ * ncy_) + 1.0);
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

    // The 13 "forward" neighbour cells and the cell itself (j > i there): each pair once.
    struct Offset {
        int dx, dy, dz;
    };
    std::vector<Offset> stencil;
    for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
                if (dz > 0 || (dz == 0 && (dy > 0 || (dy == 0 && dx > 0)))) stencil.push_back({dx, dy, dz});

    for (int cz = 0; cz < ncz_; ++cz)
        for (int cy = 0; cy < ncy_; ++cy)
            for (int cx = 0; cx < ncx_; ++cx) {
                const int c = (cz * ncy_ + cy) * ncx_ + cx;
                for (int i = cell_start_[c]; i < cell_start_[c + 1]; ++i) {
                    first_[i] = static_cast<int>(count);
                    make_room();
                    int* __restrict partner = partner_.data();
                    std::int8_t* __restrict shift_x = shift_x_.data();
                    std::int8_t* __restrict shift_y = shift_y_.data();
                    const double xi = x[i], yi = y[i], zi = z[i];
                    auto consider = [&](int j, int sx, int sy) __attribute__((always_inline)) {
                        const double dx = xi - x[j] + sx * Lx_;
                        const double dy = yi - y[j] + sy * Ly_;
                        const double dz = zi - z[j];
                        partner[count] = j;
                        shift_x[count] = static_cast<std::int8_t>(sx);
                        shift_y[count] = static_cast<std::int8_t>(sy);
                        count += (dx * dx + dy * dy + dz * dz < rc2) ? 1 : 0;
                    };
                    for (int j = i + 1; j < cell_start_[c + 1]; ++j) consider(j, 0, 0);
                    for (const Offset& o : stencil) {
                        const int nz = cz + o.dz;
                        if (nz < 0 || nz >= ncz_) continue;
                        int nx = cx + o.dx, ny = cy + o.dy, sx = 0, sy = 0;
                        // A neighbour cell across the periodic boundary holds images:
                        // j seen from i sits one period away.
                        if (nx < 0) { nx += ncx_; sx = 1; }
                        else if (nx >= ncx_) { nx -= ncx_; sx = -1; }
                        if (ny < 0) { ny += ncy_; sy = 1; }
                        else if (ny >= ncy_) { ny -= ncy_; sy = -1; }
                        const int nc = (nz * ncy_ + ny) * ncx_ + nx;
                        for (int j = cell_start_[nc]; j < cell_start_[nc + 1]; ++j) consider(j, sx, sy);
                    }
                }
            }
    first_[n] = static_cast<int>(count);
    partner_.resize(count);
    shift_x_.resize(count);
    shift_y_.resize(count);
}

}  // namespace vibroshear
