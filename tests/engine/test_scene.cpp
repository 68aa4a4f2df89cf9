// The scene's derived quantities and its refusal of impossible input.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "engine/scene.hpp"

using namespace vibroshear;

namespace {

std::string refusal(SceneParams p) {
    try {
        make_scene(p);
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("derived quantities follow docs/model.md §2") {
    SceneParams p;
    p.pressure = 10.0;
    const Scene s = make_scene(p);
    const double m = std::numbers::pi / 6.0, k = 1e5, l = std::log(0.9);
    const double zeta = -l / std::sqrt(std::numbers::pi * std::numbers::pi + l * l);
    CHECK(s.mass == doctest::Approx(m));
    CHECK(s.k_n == doctest::Approx(k));
    CHECK(s.zeta == doctest::Approx(zeta));
    CHECK(s.c_pp == doctest::Approx(2 * zeta * std::sqrt(k * m / 2)));
    CHECK(s.c_pw == doctest::Approx(2 * zeta * std::sqrt(k * m)));
    const double tc = std::numbers::pi / std::sqrt(k / (m / 2) - std::pow(s.c_pp / m, 2));
    CHECK(s.contact_time == doctest::Approx(tc));
    CHECK(s.dt == doctest::Approx(tc / 50));
    CHECK(s.Lx == 20.0);
    CHECK(s.Ly == doctest::Approx(12 * std::sqrt(3.0) / 2));
    CHECK(s.area == doctest::Approx(240 * std::sqrt(3.0) / 2));
    CHECK(s.plane_mass == doctest::Approx(240 * m));
    CHECK(s.load == doctest::Approx(10.0 * s.area));
    // the analytic restitution of the law is e_n: exp(-zeta pi / sqrt(1 - zeta^2))
    CHECK(std::exp(-zeta * std::numbers::pi / std::sqrt(1 - zeta * zeta)) == doctest::Approx(0.9));
    // initial layer about 20 d to 30 d tall (docs/model.md §1)
    CHECK(s.initial_height > 20.0);
    CHECK(s.initial_height < 30.0);
}

TEST_CASE("impossible scenes are refused, naming the value") {
    SceneParams p;
    p.restitution = 1.5;
    CHECK(contains(refusal(p), "restitution = 1.5"));
    p.restitution = 0.0;
    CHECK(contains(refusal(p), "restitution = 0"));
    p = {};
    p.restitution = -0.2;
    CHECK(contains(refusal(p), "restitution = -0.2"));
    p = {};
    p.pressure = -1.0;
    CHECK(contains(refusal(p), "pressure = -1"));
    p = {};
    p.dt_fraction = 0.5;
    CHECK(contains(refusal(p), "dt_fraction = 0.5"));
    p.dt_fraction = 0.0;
    CHECK(contains(refusal(p), "dt_fraction = 0"));
    p = {};
    p.particles = 2000000;
    CHECK(contains(refusal(p), "particles = 2000000"));
    p = {};
    p.particles = 0;
    CHECK(contains(refusal(p), "particles = 0"));
    p = {};
    p.friction = -0.5;
    CHECK(contains(refusal(p), "friction = -0.5"));
    p = {};
    p.friction = 0.5;
    p.tangential_stiffness = 0.0;
    CHECK(contains(refusal(p), "tangential_stiffness = 0"));
    p = {};
    p.wall_ny = 7;
    CHECK(contains(refusal(p), "wall_cells[1] = 7"));
    p = {};
    p.wall_nx = 2;
    CHECK(contains(refusal(p), "wall_cells[0] = 2"));
    p = {};
    p.stiffness = std::nan("");
    CHECK(contains(refusal(p), "stiffness = nan"));
    p = {};
    p.frequency = 1e4;
    p.amplitude = 1.0;
    CHECK(contains(refusal(p), "frequency = 10000"));
    p = {};
    CHECK(refusal(p) == "");
}
