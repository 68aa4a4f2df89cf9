#include "engine/placement.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <unordered_map>
#include <utility>
#include <vector>

#include "engine/random.hpp"

namespace vibroshear {

// Random sequential placement without overlap, centres 1 d away from both planes (with
// size dispersity: at least 1 d and out of contact with the wall spheres). With size
// dispersity the diameters are drawn first, uniform in [1 - w/2, 1 + w/2], from the same
// generator, and the spheres placed largest first.
ParticleState random_placement(const Scene& scene, int n, double height) {
    Random rng(scene.params.seed);
    const bool dispersed = scene.params.dispersity > 0.0;
    const double Lx = scene.Lx, Ly = scene.Ly, widest = scene.max_diameter;
    std::vector<double> x, y, z, diameter;
    if (dispersed) {
        diameter.resize(n);
        for (double& d : diameter) d = rng.uniform(scene.min_diameter, scene.max_diameter);
        // Largest first: random sequential placement jams later that way (the small ones
        // fill the gaps the large ones leave).
        std::sort(diameter.begin(), diameter.end(), std::greater<>());
    }
    // Hash grid of cells at least the widest sphere across for the overlap test.
    const int gx = static_cast<int>(Lx / widest), gy = static_cast<int>(Ly / widest);
    auto key = [&](int cx, int cy, int cz) {
        return (static_cast<std::int64_t>(cz) * gy + ((cy % gy) + gy) % gy) * gx + ((cx % gx) + gx) % gx;
    };
    std::unordered_map<std::int64_t, std::vector<int>> grid;
    const double cell_x = Lx / gx, cell_y = Ly / gy;
    const std::int64_t max_tries = 1000LL * n + 100000;
    std::int64_t tries = 0;
    while (static_cast<int>(x.size()) < n) {
        if (++tries > max_tries) {
            std::ostringstream os;
            os << "particles = " << n << ": could place only " << x.size()
               << " without overlap in the initial height " << height << " d";
            throw std::invalid_argument(os.str());
        }
        const int k = static_cast<int>(x.size());
        const double dk = dispersed ? diameter[k] : 1.0;
        const double clear = dispersed ? std::max(1.0, 0.5 * (1.0 + dk)) : 1.0;
        const double px = rng.uniform(0.0, Lx), py = rng.uniform(0.0, Ly), pz = rng.uniform(clear, height - clear);
        const int cx = std::min(static_cast<int>(px / cell_x), gx - 1);
        const int cy = std::min(static_cast<int>(py / cell_y), gy - 1);
        const int cz = static_cast<int>(pz / widest);
        bool free = true;
        for (int dz = -1; dz <= 1 && free; ++dz)
            for (int dy = -1; dy <= 1 && free; ++dy)
                for (int dx = -1; dx <= 1 && free; ++dx) {
                    auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
                    if (it == grid.end()) continue;
                    for (int j : it->second) {
                        double rx = px - x[j], ry = py - y[j];
                        rx -= Lx * std::round(rx / Lx);
                        ry -= Ly * std::round(ry / Ly);
                        const double rz = pz - z[j];
                        const double contact = dispersed ? 0.5 * (dk + diameter[j]) : 1.0;
                        if (rx * rx + ry * ry + rz * rz < contact * contact) { free = false; break; }
                    }
                }
        if (!free) continue;
        grid[key(cx, cy, cz)].push_back(static_cast<int>(x.size()));
        x.push_back(px); y.push_back(py); z.push_back(pz);
    }
    ParticleState out{std::move(x), std::move(y), std::move(z), {}, {}, {}, std::move(diameter)};
    out.vx.assign(n, 0.0); out.vy.assign(n, 0.0); out.vz.assign(n, 0.0);
    return out;
}

}  // namespace vibroshear
