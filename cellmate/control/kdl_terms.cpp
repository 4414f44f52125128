#include "cellmate/control/kdl_terms.hpp"

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include "cellmate/robot/kdl.hpp"

namespace cellmate::control {

struct KdlModelTerms::Impl {
  explicit Impl(const robot::RobotModel& m)
      : chain(robot::to_kdl_chain(m)),
        fk(chain),
        jac(chain),
        dyn(chain, KDL::Vector(m.gravity().x(), m.gravity().y(), m.gravity().z())),
        n(chain.getNrOfJoints()),
        kq(n),
        kqd(n),
        kc(n),
        kg(n),
        kj(n) {}
  KDL::Chain chain;
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac;
  KDL::ChainDynParam dyn;
  unsigned n;
  KDL::JntArray kq, kqd, kc, kg;
  KDL::Jacobian kj;
  KDL::Frame frame;
};

KdlModelTerms::KdlModelTerms(const robot::RobotModel& model) : impl_(std::make_unique<Impl>(model)) {}
KdlModelTerms::~KdlModelTerms() = default;

bool KdlModelTerms::compute(const JointVector& q, const JointVector& dq, ModelTerms& t) {
  Impl& k = *impl_;
  const int n = static_cast<int>(k.n);
  if (q.size() != n || dq.size() != n) return false;
  k.kq.data = q;
  k.kqd.data = dq;
  bool ok = k.fk.JntToCart(k.kq, k.frame) >= 0;
  // KDL's JntToJac: reference point at the chain's tip, expressed in the base (= cellmate's world, the chain
  // starts with the base pose) — the same convention as robot::tool_jacobian.
  ok = ok && k.jac.JntToJac(k.kq, k.kj) >= 0;
  ok = ok && k.dyn.JntToCoriolis(k.kq, k.kqd, k.kc) >= 0;
  ok = ok && k.dyn.JntToGravity(k.kq, k.kg) >= 0;
  if (!ok) return false;
  t.world_T_tool = robot::from_kdl(k.frame);
  t.jacobian = k.kj.data;
  t.coriolis = k.kc.data;
  t.gravity = k.kg.data;
  return true;
}

}  // namespace cellmate::control
