#pragma once
//! How a simulation ended. A failure on the way is a status, not an exception: the samples
//! written up to that point stay valid, the rest stay NaN.

namespace finger_lq {

enum class SimStatus {
  Ok = 0,                  //!< reached t_final
  NonFiniteTorque = 1,     //!< the policy returned NaN or Inf
  NonFiniteState = 2,      //!< the state became NaN or Inf (e.g. an unstable policy)
  SingularConstraint = 3,  //!< J_Phi M^-1 J_Phi^T singular at a contact posture (rank(J_Phi) < m)
  TooManyEvents = 4,       //!< more touchdowns/liftoffs than SimSettings::max_events (chattering)
  ProjectionFailed = 5,    //!< the projection onto Phi = 0 did not reach projection_tolerance
};

inline const char* to_string(SimStatus s) {
  switch (s) {
    case SimStatus::Ok:
      return "ok";
    case SimStatus::NonFiniteTorque:
      return "non-finite torque from the policy";
    case SimStatus::NonFiniteState:
      return "non-finite state";
    case SimStatus::SingularConstraint:
      return "singular constraint Jacobian";
    case SimStatus::TooManyEvents:
      return "too many contact events";
    case SimStatus::ProjectionFailed:
      return "projection onto the surface failed";
  }
  return "unknown";
}

}  // namespace finger_lq
