#pragma once
//! What an iLQR solve returns: the trajectory, the feedback law, the per-iteration trace.
#include <sstream>
#include <string>
#include <vector>

#include "finger_lq/control/ilqr_settings.hpp"
#include "finger_lq/fwd.hpp"

namespace finger_lq {

//! One iteration of the trace.
struct IlqrIteration {
  int iteration = 0;             //!< 0-based
  Scalar cost = 0;               //!< J after this iteration
  Scalar cost_change = 0;        //!< J_before - J_after (>= 0 in robust and ddp modes)
  Scalar expected_change = 0;    //!< reduction predicted by the quadratic model for the step taken
  Scalar step = 0;               //!< line-search alpha taken (0: no step)
  Scalar regularization = 0;     //!< mu of the backward pass
  Scalar gradient_norm = 0;      //!< max_k |dJ/du_k|_inf at the nominal before the step
  Scalar relative_gradient = 0;  //!< gradient_norm over its scale (IlqrSolver::stopping_criteria)
  int line_search_trials = 0;    //!< rollouts tried
  bool second_order = false;     //!< this iteration used the f_xx terms (ddp mode, robust's end game)
  Scalar derivatives_s = 0;      //!< time of a separate pass computing A_k, B_k [s]: only when the
                                 //!< last rollout's were not the nominal's (first iteration, a
                                 //!< rejected step); else the rollout computed them (in forward_s)
  Scalar backward_s = 0;         //!< time of the backward pass(es) [s]
  Scalar forward_s = 0;          //!< time of the forward pass / line search [s]
};

//! The solution: trajectory, feedback law, history, status.
template <int NX, int NU>
struct IlqrResult {
  std::vector<Vec<NX>> x;            //!< states x_0..x_N (N+1, each nx)
  std::vector<Vec<NU>> u;            //!< controls u_0..u_{N-1} [N m] (N, each nu)
  std::vector<Mat<NU, NX>> K;        //!< feedback gains, u(x, k) = u_k - K_k (x - x_k) (N, each nu x nx)
  std::vector<Vec<NU>> k;            //!< feedforward steps of the last backward pass (N, each nu)
  std::vector<Scalar> cost_history;  //!< J of the initial rollout, then after each iteration
  std::vector<IlqrIteration> trace;  //!< one entry per iteration
  IlqrStatus status = IlqrStatus::IterationLimit;
  IlqrMode mode = IlqrMode::Robust;
  int iterations = 0;            //!< iterations that took a step
  Scalar cost = 0;               //!< final J
  Scalar gradient_norm = 0;      //!< final max_k |dJ/du_k|_inf
  Scalar relative_gradient = 0;  //!< final relative gradient
  Scalar dt = 0;                 //!< step [s]

  int horizon() const { return static_cast<int>(u.size()); }
  bool converged() const { return status == IlqrStatus::Converged; }

  //! One line: mode, status, iterations, cost, gradient.
  std::string brief_report() const {
    std::ostringstream os;
    os.precision(6);
    os << "iLQR(" << to_string(mode) << "): " << to_string(status) << " after " << iterations << " iterations, cost "
       << cost << ", |dJ/du| " << gradient_norm << " (relative " << relative_gradient << "), N = " << u.size()
       << ", dt = " << dt;
    return os.str();
  }
};

}  // namespace finger_lq
