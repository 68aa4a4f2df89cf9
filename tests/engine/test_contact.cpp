// An isolated collision against the analytic linear spring-dashpot: restitution e_n
// and contact time t_c, between two flowing spheres (m_eff = m/2) and against a wall
// sphere (m_eff = m), converging as dt shrinks.
#include <doctest/doctest.h>

#include <cmath>

#include "helpers.hpp"

using namespace vibroshear;
using namespace vibroshear::testing;

namespace {

struct Collision {
    double restitution;    // |relative normal speed after| / |before|
    double duration;       // time with overlap > 0
    double energy_error;   // |KE_after - KE_before| / KE_before
};

// Two spheres 1.2 d apart along x, approaching at relative speed 1, far from both planes.
// `offset` shifts the start by a fraction of a step, to sample the contact's phase.
Collision head_on(const Scene& s, double offset = 0.0) {
    const double gap = 0.1 + offset * s.dt;
    System sys(s, particles({{{5.0, 3.0, 10.0, 0.5, 0, 0}}, {{6.0 + 2 * gap, 3.0, 10.0, -0.5, 0, 0}}}), 20.0, true);
    const double ke0 = sys.kinetic_energy();
    int in_contact = 0;
    bool touched = false;
    for (int step = 0; step < 100000; ++step) {
        sys.advance(1);
        const double r = std::abs(sys.x()[1] - sys.x()[0]);
        if (r < 1.0) { ++in_contact; touched = true; }
        else if (touched) break;
    }
    const double v_rel = std::abs(sys.vx()[1] - sys.vx()[0]);
    return {v_rel / 1.0, in_contact * s.dt, std::abs(sys.kinetic_energy() - ke0) / ke0};
}

// A sphere falling straight onto wall sphere (0, 0) of the resting vibrating plane.
Collision onto_plane(const Scene& s, double offset = 0.0) {
    const WallLattice lat(s.params.wall_nx, s.params.wall_ny);
    const WallSite w = lat.site(0, 0, 0.0);
    System sys(s, particles({{{w.x, w.y, 1.1 + offset * s.dt, 0, 0, -1.0}}}), 20.0, true);
    const double ke0 = sys.kinetic_energy();
    int in_contact = 0;
    bool touched = false;
    for (int step = 0; step < 100000; ++step) {
        sys.advance(1);
        if (sys.z()[0] - sys.bottom_z() < 1.0) { ++in_contact; touched = true; }
        else if (touched) break;
    }
    return {std::abs(sys.vz()[0]), in_contact * s.dt, std::abs(sys.kinetic_energy() - ke0) / ke0};
}

}  // namespace

// Where a contact starts within a step matters at first order for a naive dashpot
// (contact_law.hpp): every case is run at several starting phases and judged by the worst.
constexpr double phases[] = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9};

TEST_CASE("two spheres head on: restitution converges to e_n, contact lasts t_c") {
    for (double e : {0.1, 0.5, 0.9, 0.99}) {
        CAPTURE(e);
        // t_c/50 and t_c/200 as asked, and t_c/47, where t_c/dt is not a whole number
        for (auto [fraction, tolerance] : {std::pair{0.02, 5e-3}, std::pair{1.0 / 47, 5e-3}, std::pair{0.005, 1e-3}}) {
            CAPTURE(fraction);
            const Scene s = scene_with(e, fraction);
            for (double phase : phases) {
                CAPTURE(phase);
                const Collision c = head_on(s, phase);
                CHECK(std::abs(c.restitution - e) < tolerance);
                CHECK(std::abs(c.duration - s.contact_time) <= s.dt + 1e-12);
            }
        }
    }
}

TEST_CASE("a sphere hitting a plane: m_eff = m, same restitution, t_c of m_eff = m") {
    for (double e : {0.1, 0.5, 0.9}) {
        CAPTURE(e);
        for (auto [fraction, tolerance] : {std::pair{0.02, 5e-3}, std::pair{0.005, 1e-3}}) {
            CAPTURE(fraction);
            const Scene s = scene_with(e, fraction);
            const double tc_wall = contact_time(s.k_n, s.c_pw, s.mass);
            CHECK(tc_wall == doctest::Approx(std::sqrt(2.0) * s.contact_time).epsilon(1e-12));
            for (double phase : phases) {
                CAPTURE(phase);
                const Collision c = onto_plane(s, phase);
                CHECK(std::abs(c.restitution - e) < tolerance);
                CHECK(std::abs(c.duration - tc_wall) <= s.dt + 1e-12);
            }
        }
    }
}

TEST_CASE("e_n = 1: a collision's energy error falls at least as dt^2") {
    // The error depends on where the contact starts within a step: take the worst of
    // several starting phases at each dt.
    auto worst = [](double fraction) {
        const Scene s = scene_with(1.0, fraction);
        double w = 0.0;
        for (double phase : phases) w = std::max(w, head_on(s, phase).energy_error);
        return w;
    };
    const double e1 = worst(0.04), e2 = worst(0.02), e3 = worst(0.01);
    CAPTURE(e1); CAPTURE(e2); CAPTURE(e3);
    CHECK(e1 > 0.0);
    CHECK(e1 / e2 >= 4.0);
    CHECK(e2 / e3 >= 4.0);
}
