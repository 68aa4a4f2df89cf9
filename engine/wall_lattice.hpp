// A bumpy plane: a hexagonal (2D close-packed) layer of nx * ny glued spheres of
// diameter d, periodic in x and y (docs/model.md §1). Wall spheres sit at
//   x = (i + (j mod 2)/2) d + x0,  y = (j + 1/2) (sqrt(3)/2) d,  i < nx, j < ny.
// Contacts with flowing spheres are found by lattice arithmetic, never by scanning
// all wall spheres.
#pragma once

#include <vector>

namespace vibroshear {

struct WallSite {
    double x, y;  // position in the plane, with the periodic image already applied
    int index;    // which wall sphere: j nx + i
};

class WallLattice {
public:
    WallLattice(int nx, int ny);

    int nx() const { return nx_; }
    int ny() const { return ny_; }
    int size() const { return nx_ * ny_; }
    double Lx() const { return Lx_; }
    double Ly() const { return Ly_; }
    double row_spacing() const { return row_; }

    // Position of wall sphere (i, j) with the lattice shifted by x0 along x (unwrapped).
    WallSite site(int i, int j, double x0) const;

    // Every wall sphere (with the lattice shifted by x0) whose in-plane distance to
    // (x, y) is below `reach`, each as the periodic image nearest to (x, y). Appends to out.
    void sites_within(double x, double y, double x0, double reach, std::vector<WallSite>& out) const;

private:
    int nx_, ny_;
    double Lx_, Ly_, row_;
};

}  // namespace vibroshear
