// The overlap resolver for growth between flow steps (src/collisions/growth.cpp): sets spheres'
// new diameters and masses and removes the overlaps this creates, working on the store and the
// vessel only (no engine needed: a scene without pair collisions uses it too). The resolution
// rules are in growth.cpp's header comment; EventEngine::set_diameter(s) forward here.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "spoutdem/collisions/event_engine.hpp"

namespace spoutdem::collisions {

/// Sets sphere i's diameter and mass and resolves its overlaps.
GrowthResult grow_sphere(particles::ParticleStore& p, std::size_t i, double diameter_m,
                         double mass_kg, const geometry::Vessel& vessel);
/// The same for several spheres (the mergers of one spray step): all diameters and masses are
/// set first, then each sphere's overlaps are resolved in the given order; one O(N) set-up.
std::vector<GrowthResult> grow_spheres(particles::ParticleStore& p,
                                       std::span<const DiameterChange> changes,
                                       const geometry::Vessel& vessel);

}  // namespace spoutdem::collisions
