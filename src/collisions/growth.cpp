// Growth between flow steps (EventEngine::set_diameter): the new diameter may create contacts
// that the engine must not inherit as overlaps. Resolution, deterministic (fixed pass order,
// neighbours in store-index order, FIFO cascade):
//  1. move the grown sphere along Σ δ_k n_k (overlap depth times contact normal, walls included),
//     at most its deepest single overlap per pass, up to 8 Jacobi passes while each halves the
//     total overlap (a sphere in a gas); a pass that increases it is undone;
//  2. if it is caged (a packed bed), push the overlapping neighbours outwards along the contact
//     normal, cascading to the spheres they then overlap (at most 4096 moves; a sphere pushed
//     against a wall stays and pushes its pusher back instead);
//  3. if that does not clear every overlap, undo step 2 and cap the diameter at the free space.
// A sphere is placed at σ (1 + 1e-11) from each partner, clear of the 1e-9 overlap diagnostic.
#include <algorithm>
#include <cmath>
#include <deque>
#include <string>

#include "spoutdem/collisions/growth.hpp"
#include "spoutdem/collisions/prediction.hpp"
#include "spoutdem/core/error.hpp"

namespace spoutdem::collisions {
namespace {

constexpr double kClear = 1e-11;
constexpr int kJacobiPasses = 8;
constexpr int kMaxPushes = 4096;

/// A static cell list over the store for neighbour queries, updated as spheres move.
class LocalGrid {
 public:
  LocalGrid(particles::ParticleStore& p, const geometry::Vessel& v) : p_(p), v_(v) {
    double dmax = 0.0;
    for (double d : p.diameter) dmax = std::max(dmax, d);
    if (!(dmax > 0.0)) dmax = v.size.maxCoeff();
    g_ = GridGeometry::make(v, dmax * (1.0 + 1e-9), 32 * p.size() + 65536);
    cells_.reset(g_.count(), p.size(), false);
    cell_.resize(p.size());
    for (std::size_t s = 0; s < p.size(); ++s) {
      cell_[s] = cell_of(p.position[s]);
      cells_.insert(static_cast<std::uint32_t>(s), cell_[s]);
    }
  }
  /// Overlapping neighbours b of a, in index order: (b, unit normal from b to a, depth).
  struct Contact {
    std::size_t b;
    Vec3 n;
    double depth;
  };
  std::vector<Contact> contacts(std::size_t a) const {
    std::vector<Contact> out;
    const Vec3& xa = p_.position[a];
    const double ra = 0.5 * p_.diameter[a];
    const int cx = g_.coord(xa[0], 0), cy = g_.coord(xa[1], 1), cz = g_.coord(xa[2], 2);
    for_each_neighbour_cell(g_, cx, cy, cz, [&](std::uint32_t c) {
      for (const std::uint32_t b : cells_.members(c)) {
        if (b == a) continue;
        Vec3 r = xa - p_.position[b];
        for (int k = 0; k < 3; ++k)
          if (v_.periodic[k]) r[k] = min_image(r[k], v_.size[k]);
        const double sigma = ra + 0.5 * p_.diameter[b];
        const double d2 = r.squaredNorm();
        if (d2 >= sigma * sigma) continue;
        const double dist = std::sqrt(d2);
        const Vec3 n = dist > 0.0 ? Vec3(r / dist) : Vec3(Vec3::UnitZ());
        out.push_back({b, n, sigma * (1.0 + kClear) - dist});
      }
    });
    std::sort(out.begin(), out.end(), [](const Contact& x, const Contact& y) { return x.b < y.b; });
    return out;
  }
  /// Displacement that takes sphere a out of the walls (zero if clear).
  Vec3 wall_push(std::size_t a) const {
    Vec3 d = Vec3::Zero();
    const double r = 0.5 * p_.diameter[a];
    for (int k = 0; k < 3; ++k) {
      if (v_.periodic[k]) continue;
      const double x = p_.position[a][k];
      if (x < r) d[k] = r * (1.0 + kClear) - x;
      if (x > v_.size[k] - r) d[k] = v_.size[k] - r * (1.0 + kClear) - x;
    }
    return d;
  }
  void move(std::size_t a, const Vec3& d) {
    Vec3 x = p_.position[a] + d;
    for (int k = 0; k < 3; ++k)
      if (v_.periodic[k]) x[k] -= v_.size[k] * std::floor(x[k] / v_.size[k]);
    place(a, x);
  }
  void place(std::size_t a, const Vec3& x) {
    p_.position[a] = x;
    const std::uint32_t c = cell_of(x);
    if (c != cell_[a]) {
      cells_.remove(static_cast<std::uint32_t>(a), cell_[a]);
      cells_.insert(static_cast<std::uint32_t>(a), c);
      cell_[a] = c;
    }
  }

 private:
  std::uint32_t cell_of(const Vec3& x) const {
    return g_.linear(g_.coord(x[0], 0), g_.coord(x[1], 1), g_.coord(x[2], 2));
  }
  particles::ParticleStore& p_;
  const geometry::Vessel& v_;
  GridGeometry g_;
  CellList cells_;
  std::vector<std::uint32_t> cell_;
};

double total_depth(const std::vector<LocalGrid::Contact>& c, const Vec3& wall) {
  double s = wall.lpNorm<1>();
  for (const auto& x : c) s += x.depth;
  return s;
}

/// Step 2: the pushing cascade. Returns false (nothing to undo by the caller beyond `moved`) if
/// it ran out of moves or left an overlap.
bool push_cascade(LocalGrid& grid, std::size_t i, std::vector<std::pair<std::size_t, Vec3>>& moved,
                  const particles::ParticleStore& p) {
  std::deque<std::size_t> work{i};
  int pushes = 0;
  while (!work.empty()) {
    const std::size_t a = work.front();
    work.pop_front();
    const Vec3 wa = grid.wall_push(a);
    if (wa.squaredNorm() > 0.0) {
      moved.emplace_back(a, p.position[a]);
      grid.move(a, wa);
    }
    for (const auto& c : grid.contacts(a)) {
      if (++pushes > kMaxPushes) return false;
      // Push b away from a; what the walls stop of that push goes back onto a.
      moved.emplace_back(c.b, p.position[c.b]);
      grid.move(c.b, -c.depth * c.n);
      const Vec3 back = grid.wall_push(c.b);
      if (back.squaredNorm() > 0.0) {
        grid.move(c.b, back);
        moved.emplace_back(a, p.position[a]);
        grid.move(a, back);  // restores the separation from b that the push made
        work.push_back(a);
      }
      work.push_back(c.b);
    }
  }
  for (const auto& m : moved)
    if (!grid.contacts(m.first).empty() || grid.wall_push(m.first).squaredNorm() > 0.0)
      return false;
  return grid.contacts(i).empty() && grid.wall_push(i).squaredNorm() == 0.0;
}

/// Step 3: the largest diameter sphere i has room for at its place.
double free_diameter(const LocalGrid& grid, const particles::ParticleStore& p, std::size_t i,
                     const geometry::Vessel& v) {
  double d = p.diameter[i];
  for (const auto& c : grid.contacts(i)) {
    // dist = σ (1 + kClear) − depth; room for a radius dist − R_b.
    const double sigma = 0.5 * (p.diameter[i] + p.diameter[c.b]);
    const double dist = sigma * (1.0 + kClear) - c.depth;
    d = std::min(d, 2.0 * (dist - 0.5 * p.diameter[c.b]));
  }
  for (int k = 0; k < 3; ++k) {
    if (v.periodic[k]) continue;
    const double x = p.position[i][k];
    d = std::min(d, 2.0 * std::min(x, v.size[k] - x));
  }
  d *= 1.0 - 1e-9;
  if (!(d > 0.0)) throw RuntimeError("set_diameter: sphere " + std::to_string(i) + " has no room");
  return d;
}

}  // namespace

namespace {

/// Resolves the overlaps of sphere i, whose diameter and mass are already set (steps 1–3).
GrowthResult resolve(LocalGrid& grid, particles::ParticleStore& p, std::size_t i,
                     const geometry::Vessel& v) {
  GrowthResult res;
  res.diameter_m = p.diameter[i];
  // 1. Move the grown sphere itself, never farther per pass than its deepest single overlap:
  // that clears one contact exactly, while a sphere overlapping many neighbours all around
  // (whose weighted normals need not cancel) is not thrown across the box. A pass that does
  // not halve the total overlap ends the search (caged); one that increases it is undone.
  const Vec3 start = p.position[i];
  Vec3 last = start;  // position before the latest pass
  double depth = kNever;
  for (int pass = 0; pass <= kJacobiPasses; ++pass) {
    const auto contacts = grid.contacts(i);
    const Vec3 wall = grid.wall_push(i);
    const double now = total_depth(contacts, wall);
    if (now == 0.0) break;
    if (!(now < 0.5 * depth)) {  // no longer converging: caged
      if (!(now < depth)) {      // and that pass made it worse: undo it
        grid.place(i, last);
        res.passes = pass - 1;
      }
      break;
    }
    depth = now;
    if (pass == kJacobiPasses) break;
    last = p.position[i];
    Vec3 d = wall;
    double deepest = wall.lpNorm<Eigen::Infinity>();
    for (const auto& c : contacts) {
      d += c.depth * c.n;
      deepest = std::max(deepest, c.depth);
    }
    const double len = d.norm();
    if (len > deepest) d *= deepest / len;
    grid.move(i, d);
    res.passes = pass + 1;
  }
  auto clear = [&] { return grid.contacts(i).empty() && grid.wall_push(i).squaredNorm() == 0.0; };
  if (!clear()) {
    // 2. Caged: push the neighbours.
    std::vector<std::pair<std::size_t, Vec3>> moved;
    if (!push_cascade(grid, i, moved, p)) {
      // 3. Undo the cascade (in reverse) and take the room there is.
      for (auto it = moved.rbegin(); it != moved.rend(); ++it) grid.place(it->first, it->second);
      res.shrunk = true;
      res.diameter_m = free_diameter(grid, p, i, v);
      p.diameter[i] = res.diameter_m;
    }
  }
  Vec3 disp = p.position[i] - start;
  for (int k = 0; k < 3; ++k)
    if (v.periodic[k]) disp[k] = min_image(disp[k], v.size[k]);
  res.displacement_m = disp.norm();
  return res;
}

}  // namespace

void check_growth(const particles::ParticleStore& p, std::size_t i, double diameter_m,
                  double mass_kg) {
  SPOUTDEM_ASSERT(i < p.size(), "set_diameter: index out of range");
  if (!(diameter_m > 0.0) || !(mass_kg > 0.0))
    throw RuntimeError("growth of particle " + std::to_string(p.id[i]) + " to " +
                       std::to_string(diameter_m) + " m, " + std::to_string(mass_kg) +
                       " kg: diameter and mass must be positive");
}

GrowthResult grow_sphere(particles::ParticleStore& p, std::size_t i, double diameter_m,
                         double mass_kg, const geometry::Vessel& v) {
  check_growth(p, i, diameter_m, mass_kg);
  p.diameter[i] = diameter_m;
  p.mass[i] = mass_kg;
  LocalGrid grid(p, v);
  return resolve(grid, p, i, v);
}

std::vector<GrowthResult> grow_spheres(particles::ParticleStore& p,
                                       std::span<const DiameterChange> changes,
                                       const geometry::Vessel& v) {
  for (const DiameterChange& c : changes) {
    check_growth(p, c.index, c.diameter_m, c.mass_kg);
    p.diameter[c.index] = c.diameter_m;
    p.mass[c.index] = c.mass_kg;
  }
  std::vector<GrowthResult> out;
  out.reserve(changes.size());
  if (changes.empty()) return out;
  LocalGrid grid(p, v);  // one O(N) set-up for the whole batch, cells sized for the new diameters
  for (const DiameterChange& c : changes) out.push_back(resolve(grid, p, c.index, v));
  return out;
}

}  // namespace spoutdem::collisions
