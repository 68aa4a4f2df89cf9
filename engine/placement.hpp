// The study's start (docs/model.md §1): the flowing spheres at random between the planes.
#pragma once

#include "engine/scene.hpp"
#include "engine/state.hpp"

namespace vibroshear {

// n spheres placed at random without overlap between the planes at 0 and `height`
// (seed: scene.params.seed), at rest; with size dispersity their diameters too.
ParticleState random_placement(const Scene& scene, int n, double height);

}  // namespace vibroshear
