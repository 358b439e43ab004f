#pragma once
//! The iLQR's algorithm choice, its outcome and its settings (ilqr.hpp says what each mode does).
#include "finger_lq/fwd.hpp"

namespace finger_lq {

enum class IlqrMode { Paper, Robust, Ddp };
enum class IlqrStatus { Converged, IterationLimit, LineSearchFailed, NonFinite };

//! Every mode, the default first (the order task files and their messages list them in). Their names
//! are to_string's, written once: the task files, the CLI and Python's IlqrMode all use it.
inline constexpr IlqrMode kIlqrModes[] = {IlqrMode::Robust, IlqrMode::Paper, IlqrMode::Ddp};

inline const char* to_string(IlqrMode m) {
  switch (m) {
    case IlqrMode::Paper:
      return "paper";
    case IlqrMode::Robust:
      return "robust";
    case IlqrMode::Ddp:
      return "ddp";
  }
  return "?";
}
inline const char* to_string(IlqrStatus s) {
  switch (s) {
    case IlqrStatus::Converged:
      return "converged";
    case IlqrStatus::IterationLimit:
      return "iteration limit";
    case IlqrStatus::LineSearchFailed:
      return "line search failed";
    case IlqrStatus::NonFinite:
      return "non-finite values";
  }
  return "?";
}

//! Solver settings. Defaults reach the paper's free-phase optimum to ~1e-12 relative cost.
struct IlqrSettings {
  //! The largest max_iterations accepted: the trace is reserved up front for that many.
  static constexpr int kMaxIterations = 100000;
  IlqrMode mode = IlqrMode::Robust;  //!< paper, robust (default) or ddp
  int max_iterations =
      1000;  //!< iteration limit, at most kMaxIterations (each: derivatives, backward pass, forward pass)
  Scalar gradient_tolerance = 1e-9;  //!< relative gradient bound (IlqrSolver::stopping_criteria)
  Scalar cost_tolerance = 1e-15;     //!< relative cost change / expected reduction bound
  int max_line_search = 30;          //!< backtracking steps alpha = 1, f, f^2, ... (robust, ddp)
  Scalar line_search_factor = 0.5;   //!< f in (0, 1)
  Scalar armijo = 1e-4;              //!< accept when actual >= armijo * expected reduction, in [0, 1)
  Scalar reg_init = 0;               //!< initial mu (dimensionless: Q_uu + mu s I, s = max diag(dt R))
  Scalar reg_min = 1e-6;             //!< Tassa's lambdaMin: below it mu snaps to 0
  Scalar reg_max = 1e10;             //!< Tassa's lambdaMax: above it the solve stops (LineSearchFailed)
  Scalar reg_factor = 1.6;           //!< Tassa's lambdaFactor, > 1
  //! Control bounds in the backward pass. false (default): the box QP holds at a bound only the
  //! components whose nominal u_k is already there (an active set taken from the nominal), and
  //! the feedback rollout clamps into the box. true: Tassa's box on the whole feedforward,
  //! lower <= u_k + k_k <= upper. On the paper's problem the LQ feedforward from zero torque
  //! reaches ~250 N m near the end of the horizon (cancelled by the feedback on the deviation),
  //! so the full box distorts the step and stalls; the default converges for mild bounds.
  bool full_box = false;
  //! Robust mode's end game (Ddp always uses the second-order terms; Paper never). Gauss-Newton
  //! converges only linearly near the optimum when the residual is not small (on the paper's free
  //! phase the cost gap shrinks by a factor ~3.7 per iteration), while the exact second-order pass
  //! (Ddp's f_xx terms, analytic) converges quadratically once close. So once two successive
  //! iterations take full steps at mu = 0 and the second's cost reduction is between
  //! `end_game_contraction` and 1 times the first's (a settled linear rate), the backward pass tries
  //! the second-order terms first, for as long as their steps stay full steps at mu = 0
  //! (IlqrSolver::end_game). The line search still never lets the cost rise.
  bool end_game = true;
  Scalar end_game_contraction = 0.1;  //!< in [0, 1]: the reduction ratio that counts as a linear rate
  //! The end game's second trigger (issue 16, longer chains): Gauss-Newton also stalls when two
  //! successive iterations backtrack (alpha < 1 at mu = 0) and each lowers J by at most
  //! `end_game_stall` times J: its model then misses curvature that the second-order terms hold (on the
  //! uniform 6-link chain every step from the tenth on backtracks to alpha 0.125-0.5 and the solve
  //! creeps for 135 iterations). The second-order pass is then tried, under the same rules as above
  //! (alpha = 1 only, Gauss-Newton where its Q_uu is not positive definite or its step is rejected); a
  //! rejected Newton trial needs two fresh stalls before the next. In [0, 1]; 0 turns this trigger off.
  Scalar end_game_stall = 1e-3;

  //! Throws InvalidArgument naming the field if a value is out of range.
  void validate() const;
};

}  // namespace finger_lq
