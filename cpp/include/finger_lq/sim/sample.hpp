#pragma once
//! One recorded instant of a hybrid simulation: the state, the torque, the contact quantities.
#include <limits>
#include <string>

#include "finger_lq/errors.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! The mode of the hybrid system.
enum class Phase : int {
  Free = 0,     //!< no contact: eq. 1 with tau, lambda = 0
  Contact = 1,  //!< on the surface: the DAE (eqs. 3-5), lambda solved
};

inline const char* to_string(Phase p) { return p == Phase::Free ? "free" : "contact"; }

//! One instant t of the simulation. Members are preset to NaN (ids to -1), so a sample the
//! simulator never wrote is recognisable. The vectors are JointVec / ConstraintVec (fwd.hpp): Vec<N>
//! and Vec<M> themselves for fixed sizes, bounded by kMaxDynamicJoints joints and 2 constraints for
//! Dynamic ones, so a sample (and a ContactEvent holding two) is copied without a heap allocation.
template <int N, int M = 1>
struct Sample {
  static constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();

  Scalar t = nan;             //!< time [s]
  int step = -1;              //!< control interval k: t in [k dt, (k+1) dt]; grid samples have t = k dt
  Phase phase = Phase::Free;  //!< mode after any event at this instant
  int controller = -1;        //!< id of the controller whose torque is applied (Command::controller)
  bool pulling = false;       //!< in contact with some lambda_i < 0 (the finger pulls on the surface)
  JointVec<N> theta;          //!< joint angles [rad] (n)
  JointVec<N> thetadot;       //!< joint velocities [rad/s] (n)
  JointVec<N> tau;            //!< joint torques applied from t on (zero-order hold) [N m] (n)
  ConstraintVec<M> lambda;    //!< contact multipliers [N] (m); > 0 presses; 0 in free motion
  Vec2 tip;                   //!< fingertip position p = H(theta) [m] (2)
  Vec2 tip_velocity;          //!< fingertip velocity J thetadot [m/s] (2)
  ConstraintVec<M> phi;       //!< Phi(p) [m] (m); < 0 on the free side
  ConstraintVec<M> phidot;    //!< J_Phi thetadot [m/s] (m)
  Vec2 force;                 //!< f = (dPhi/dp)^T lambda (eq. 5), the force the fingertip applies [N] (2)

  //! Sizes every vector for n joints and m constraints and fills it with NaN; never allocates.
  //! Throws InvalidArgument (field "n" or "m") for a size the storage cannot hold: other than N, M
  //! when fixed, above kMaxDynamicJoints joints or 2 constraints when Dynamic.
  void reset(int n, int m) {
    if (!fits(n, N, max_joints(N))) throw_bad_size("n", n, N, max_joints(N));
    if (!fits(m, M, max_constraints(M))) throw_bad_size("m", m, M, max_constraints(M));
    t = nan;
    step = -1;
    phase = Phase::Free;
    controller = -1;
    pulling = false;
    theta.setConstant(n, nan);
    thetadot.setConstant(n, nan);
    tau.setConstant(n, nan);
    lambda.setConstant(m, nan);
    tip.setConstant(nan);
    tip_velocity.setConstant(nan);
    phi.setConstant(m, nan);
    phidot.setConstant(m, nan);
    force.setConstant(nan);
  }

 private:
  static bool fits(int size, int fixed, int bound) {
    return fixed == Dynamic ? (size >= 0 && size <= bound) : size == fixed;
  }
  [[noreturn]] static void throw_bad_size(const char* field, int size, int fixed, int bound) {
    const std::string what = fixed == Dynamic ? " exceeds the run-time-sized sample's bound of " + std::to_string(bound)
                                              : " does not match the compile-time size " + std::to_string(fixed);
    throw InvalidArgument(std::string("Sample::reset: ") + field + " = " + std::to_string(size) + what, field);
  }
};

}  // namespace finger_lq
