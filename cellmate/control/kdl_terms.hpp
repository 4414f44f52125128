// cellmate/control/kdl_terms.hpp — the ModelTerms of the Cartesian impedance controller (tool pose, Jacobian,
// C(q,q̇)q̇, g(q)) computed by Orocos KDL instead of cellmate's own dynamics: the field's reference, as a
// cross-check (tests/control) and as the peer in `cellmate bench control`. Not for the 1 kHz path: KDL's
// solvers are slower (measured there) and are not checked for heap allocation.
#pragma once

#include <memory>

#include "cellmate/control/cartesian_impedance.hpp"

namespace cellmate::control {

class KdlModelTerms {
 public:
  explicit KdlModelTerms(const robot::RobotModel& model);
  ~KdlModelTerms();
  KdlModelTerms(const KdlModelTerms&) = delete;
  KdlModelTerms& operator=(const KdlModelTerms&) = delete;

  /// Fills `terms` at (q, q̇); false when a KDL solver reports an error.
  bool compute(const JointVector& q, const JointVector& dq, ModelTerms& terms);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cellmate::control
