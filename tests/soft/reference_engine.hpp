// The soft-sphere engine before the half lists (full neighbour lists, each pair computed from
// both sides; commit 158f55f), kept in the tests as the reference the engine must reproduce bit
// for bit (reference_engine.cpp). The interface of soft::SoftEngine.
#pragma once

#include <memory>
#include <span>

#include "spoutdem/soft/soft_engine.hpp"

namespace spoutdem::soft::reference {

class FullListEngine {
 public:
  FullListEngine(const geometry::Vessel& vessel, const SoftParams& params);
  ~FullListEngine();
  FullListEngine(FullListEngine&&) noexcept;
  FullListEngine& operator=(FullListEngine&&) noexcept;
  FullListEngine(const FullListEngine&) = delete;
  FullListEngine& operator=(const FullListEngine&) = delete;

  SoftStats advance(particles::ParticleStore& p, double t0, double dt,
                    std::span<const Vec3> accel = {});
  ContactHistory history() const;
  void set_history(const ContactHistory& h);

  struct Impl;

 private:
  SoftParams params_;
  geometry::Vessel vessel_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace spoutdem::soft::reference
