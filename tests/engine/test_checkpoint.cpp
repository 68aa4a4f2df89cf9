// Checkpoints do not perturb a run: save() leaves the system as it is, and a system
// restored from a save continues bit for bit as the one saved, whatever step it was
// saved at (between list builds included).
#include <doctest/doctest.h>

#include <cmath>

#include "helpers.hpp"

using namespace vibroshear;
using namespace vibroshear::testing;

namespace {

// Every number of the public state, compared bit for bit.
bool same_state(const System& a, const System& b, bool contact_builds = true) {
    bool same = a.step() == b.step() && a.top_z() == b.top_z() && a.top_vz() == b.top_vz() && a.top_x() == b.top_x() &&
                a.bottom_z() == b.bottom_z() && a.Fx_top() == b.Fx_top() && a.Fz_top() == b.Fz_top() &&
                a.Fz_bottom() == b.Fz_bottom() && a.rebuilds() == b.rebuilds() &&
                (!contact_builds || a.contact_builds() == b.contact_builds()) && a.contacts() == b.contacts() && a.skin() == b.skin() &&
                a.health().max_overlap == b.health().max_overlap;
    for (int i = 0; i < a.size() && same; ++i)
        same = a.x()[i] == b.x()[i] && a.y()[i] == b.y()[i] && a.z()[i] == b.z()[i] && a.vx()[i] == b.vx()[i] &&
               a.vy()[i] == b.vy()[i] && a.vz()[i] == b.vz()[i] && a.fx()[i] == b.fx()[i] && a.fy()[i] == b.fy()[i] &&
               a.fz()[i] == b.fz()[i];
    return same;
}

bool same_sums(const StepSums& a, const StepSums& b) {
    return a.steps == b.steps && a.H == b.H && a.Fx_top == b.Fx_top && a.Fz_top == b.Fz_top &&
           a.Fz_bottom == b.Fz_bottom && a.power == b.power && a.max_overlap == b.max_overlap;
}

// A dense vibrated layer (many contact-list builds between Verlet builds) and a fast
// vibrated gas (wide skin, wide contact margin).
SceneParams layer() { return vibrated_layer(); }
SceneParams gas() {
    SceneParams p;
    p.particles = 600;
    p.wall_nx = 10;
    p.wall_ny = 8;
    p.frequency = 2.0;
    p.amplitude = 2.0;
    return p;
}

}  // namespace

TEST_CASE("save() does not perturb a run: with saves in the middle it is bit for bit the run without") {
    for (const SceneParams& p : {layer(), gas()}) {
        const Scene scene = make_scene(p);
        System straight(scene), saved(scene);
        const std::int64_t warm = std::llround(2.0 / scene.dt);
        straight.advance(warm);
        saved.advance(warm);
        StepSums a, b;
        for (int block = 0; block < 20; ++block) {
            straight.advance(97, a);
            saved.advance(97, b);
            (void)saved.save();
            (void)saved.save();  // twice: still nothing moves
        }
        CHECK(straight.rebuilds() > 2);
        CHECK(straight.contact_builds() > straight.rebuilds());
        CHECK(same_state(straight, saved));
        CHECK(same_sums(a, b));
    }
}

TEST_CASE("a system restored from any step continues bit for bit as the one saved, lists included") {
    for (const SceneParams& p : {layer(), gas()}) {
        const Scene scene = make_scene(p);
        CAPTURE(p.frequency);
        System straight(scene);
        straight.advance(std::llround(2.0 / scene.dt));
        // Saves at steps that are neither Verlet nor contact-list builds (mostly), each
        // restored into a fresh system (its own random start overwritten) run alongside.
        int restored_between_builds = 0;
        for (int block = 0; block < 6; ++block) {
            straight.advance(53 + 31 * block);
            const SystemState state = straight.save();
            System copy(scene);
            copy.restore(state);
            CHECK(same_state(straight, copy));
            CHECK(copy.neighbours().partner() == straight.neighbours().partner());
            CHECK(copy.neighbours().shift_x() == straight.neighbours().shift_x());
            CHECK(copy.bottom_pairs().particle == straight.bottom_pairs().particle);
            CHECK(copy.top_pairs().x == straight.top_pairs().x);
            const std::int64_t builds = straight.contact_builds();
            StepSums a, b;
            System reference = straight;  // a copy running on, never saved
            reference.advance(700, a);
            copy.advance(700, b);
            CHECK(same_state(reference, copy));
            CHECK(same_sums(a, b));
            if (reference.contact_builds() > builds) ++restored_between_builds;
            // And the copy's own save is the state the reference would save.
            const SystemState s1 = reference.save(), s2 = copy.save();
            CHECK(s1.x_ref == s2.x_ref);
            CHECK(s1.z_contact == s2.z_contact);
            CHECK(s1.contact_margin == s2.contact_margin);
        }
        CHECK(restored_between_builds > 0);
    }
}

TEST_CASE("a state without the lists' references (saved right after a rebuild) is restored by a rebuild") {
    const Scene scene = make_scene(layer());
    System s(scene);
    s.advance(300);
    s.rebuild_neighbours();
    SystemState state = s.save();
    state.lists = false;
    System t(scene);
    t.restore(state);
    s.advance(500);
    t.advance(500);
    CHECK(same_state(s, t, false));  // such a state does not count the contact-list builds
}
