#include "engine/wall_lattice.hpp"

#include <cmath>

namespace vibroshear {

WallLattice::WallLattice(int nx, int ny)
    : nx_(nx), ny_(ny), Lx_(nx), Ly_(ny * std::sqrt(3.0) / 2.0), row_(std::sqrt(3.0) / 2.0) {}

WallSite WallLattice::site(int i, int j, double x0) const {
    return {i + 0.5 * (j % 2) + x0, (j + 0.5) * row_, j * nx_ + i};
}

void WallLattice::sites_within(double x, double y, double x0, double reach, std::vector<WallSite>& out) const {
    const double reach2 = reach * reach;
    // Rows whose y lies within reach (as unwrapped row numbers, then wrapped).
    const int j_lo = static_cast<int>(std::floor((y - reach) / row_ - 0.5));
    const int j_hi = static_cast<int>(std::ceil((y + reach) / row_ - 0.5));
    for (int jj = j_lo; jj <= j_hi; ++jj) {
        const int j = ((jj % ny_) + ny_) % ny_;
        const double wy = (jj + 0.5) * row_;  // image of row j nearest to y
        const double dy = y - wy;
        if (dy * dy >= reach2) continue;
        const double offset = 0.5 * (j % 2) + x0;  // x of column 0 in this row
        const int i_lo = static_cast<int>(std::floor(x - reach - offset));
        const int i_hi = static_cast<int>(std::ceil(x + reach - offset));
        for (int ii = i_lo; ii <= i_hi; ++ii) {
            const double wx = ii + offset;
            const double dx = x - wx;
            if (dx * dx + dy * dy < reach2) out.push_back({wx, wy, j * nx_ + ((ii % nx_) + nx_) % nx_});
        }
    }
}

}  // namespace vibroshear
