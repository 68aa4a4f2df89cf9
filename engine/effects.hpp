// The optional physics of a scene as a compile-time choice (docs/model.md §8): the
// hot loop (engine/run.cpp) is a template over the effects a scene calls for, and
// with_effects maps a scene's runtime flags to its instantiation once per call of
// System::advance (or a force evaluation outside a run), not per sphere or contact.
// A scene without gravity, friction, dispersity or the energy account then runs the
// loop of a program that has none of them.
#pragma once

#include "engine/contact_law.hpp"

namespace vibroshear {

// The runtime flags: which effects a scene (and a run) calls for.
struct Effects {
    bool gravity = false;    // a weight along -z (scene.params.gravity > 0)
    bool energy = false;     // the energy account is kept (System::start_energy_account)
    bool friction = false;   // tangential springs, spins and torques (scene.params.friction > 0)
    bool hertz = false;      // the normal law is Hertz's, else the linear spring-dashpot
    bool dispersed = false;  // size dispersity (scene.params.dispersity > 0)
};

// The compile-time choice: the flags as constants and the normal law as a type.
template <bool G, bool E, bool F, class L, bool D>
struct EffectChoice {
    static constexpr bool gravity = G, energy = E, friction = F, dispersed = D;
    using Law = L;
};

// Calls f(EffectChoice<...>{}) with the choice that matches `e`, and returns what f
// returns (every instantiation of f must return the same type).
template <class Fn>
decltype(auto) with_effects(const Effects& e, Fn&& f) {
    auto law = [&]<bool G, bool E, bool F, bool D>() -> decltype(auto) {
        if (e.hertz) return f(EffectChoice<G, E, F, HertzSpringDashpot, D>{});
        return f(EffectChoice<G, E, F, LinearSpringDashpot, D>{});
    };
    auto sizes = [&]<bool G, bool E, bool F>() -> decltype(auto) {
        if (e.dispersed) return law.template operator()<G, E, F, true>();
        return law.template operator()<G, E, F, false>();
    };
    auto friction = [&]<bool G, bool E>() -> decltype(auto) {
        if (e.friction) return sizes.template operator()<G, E, true>();
        return sizes.template operator()<G, E, false>();
    };
    auto energy = [&]<bool G>() -> decltype(auto) {
        if (e.energy) return friction.template operator()<G, true>();
        return friction.template operator()<G, false>();
    };
    if (e.gravity) return energy.template operator()<true>();
    return energy.template operator()<false>();
}

}  // namespace vibroshear
