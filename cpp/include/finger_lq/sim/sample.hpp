#pragma once
//! One recorded instant of a hybrid simulation: the state, the torque, the contact quantities.
#include <limits>

#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! The mode of the hybrid system.
enum class Phase : int {
  Free = 0,     //!< no contact: eq. 1 with tau, lambda = 0
  Contact = 1,  //!< on the surface: the DAE (eqs. 3-5), lambda solved
};

inline const char* to_string(Phase p) { return p == Phase::Free ? "free" : "contact"; }

//! One instant t of the simulation. Members are preset to NaN (ids to -1), so a sample the
//! simulator never wrote is recognisable.
template <int N, int M = 1>
struct Sample {
  static constexpr Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();

  Scalar t = nan;             //!< time [s]
  int step = -1;              //!< control interval k: t in [k dt, (k+1) dt]; grid samples have t = k dt
  Phase phase = Phase::Free;  //!< mode after any event at this instant
  int controller = -1;        //!< id of the controller whose torque is applied (Command::controller)
  bool pulling = false;       //!< in contact with some lambda_i < 0 (the finger pulls on the surface)
  Vec<N> theta;               //!< joint angles [rad] (n)
  Vec<N> thetadot;            //!< joint velocities [rad/s] (n)
  Vec<N> tau;                 //!< joint torques applied from t on (zero-order hold) [N m] (n)
  Vec<M> lambda;              //!< contact multipliers [N] (m); > 0 presses; 0 in free motion
  Vec2 tip;                   //!< fingertip position p = H(theta) [m] (2)
  Vec2 tip_velocity;          //!< fingertip velocity J thetadot [m/s] (2)
  Vec<M> phi;                 //!< Phi(p) [m] (m); < 0 on the free side
  Vec<M> phidot;              //!< J_Phi thetadot [m/s] (m)
  Vec2 force;                 //!< f = (dPhi/dp)^T lambda (eq. 5), the force the fingertip applies [N] (2)

  //! Sizes every vector for n joints and m constraints and fills it with NaN (allocates for Dynamic sizes).
  void reset(int n, int m) {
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
};

}  // namespace finger_lq
