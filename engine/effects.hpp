// The optional physics of a scene as a compile-time choice (docs/model.md §8): the
// hot loop (engine/run.cpp) is a template over the effects a scene calls for, and
// with_effects maps a scene's runtime flags to its instantiation once per call of
// System::advance (or a force evaluation outside a run), not per sphere or contact.
// A scene without gravity, friction, dispersity or the energy account then runs the
// loop of a program that has none of them.
#pragma once

#include "engine/contact_law.hpp"
#include "engine/scene.hpp"

namespace vibroshear {

// The runtime flags: which effects a scene (and a run) calls for.
struct Effects {
    bool gravity = false;    // a weight along -z (scene.params.gravity > 0)
    bool energy = false;     // the energy account is kept (System::start_energy_account)
    bool friction = false;   // tangential springs, spins and torques (scene.params.friction > 0)
    ContactLaw law = ContactLaw::linear;  // the normal contact law
    bool dispersed = false;  // size dispersity (scene.params.dispersity > 0)
};

// The compile-time choice: the flags as constants and the normal law as a type.
template <bool G, bool E, bool F, class L, bool D>
struct EffectChoice {
    static constexpr bool gravity = G, energy = E, friction = F, dispersed = D;
    using Law = L;
};

// Calls f.template operator()<Law>() with the type of the normal law `law`
// (engine/contact_law.hpp), and returns what it returns. A new law goes here too.
template <class Fn>
decltype(auto) with_law(ContactLaw law, Fn&& f) {
    if (law == ContactLaw::hertz) return f.template operator()<HertzSpringDashpot>();
    return f.template operator()<LinearSpringDashpot>();
}

// Calls f(EffectChoice<...>{}) with the choice that matches `e`, and returns what f
// returns (every instantiation of f must return the same type).
template <class Fn>
decltype(auto) with_effects(const Effects& e, Fn&& f) {
    auto sizes = [&]<bool G, bool E, bool F>() -> decltype(auto) {
        return with_law(e.law, [&]<class L>() -> decltype(auto) {
            if (e.dispersed) return f(EffectChoice<G, E, F, L, true>{});
            return f(EffectChoice<G, E, F, L, false>{});
        });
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
