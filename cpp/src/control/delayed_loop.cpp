// The delayed loop's matrix and spectral radius (control/delayed_loop.hpp), compiled once: EigenSolver.
#include "finger_lq/control/delayed_loop.hpp"

#include <Eigen/Eigenvalues>
#include <string>

#include "finger_lq/errors.hpp"

namespace finger_lq {

MatX delayed_loop_matrix(const MatX& A, const MatX& B, const MatX& Kx, int delay_steps) {
  const char* w = "delayed_loop_matrix";
  detail::require(delay_steps >= 0, std::string(w) + ": delay_steps must be >= 0, got " + std::to_string(delay_steps),
                  "delay_steps");
  const Eigen::Index nr = A.rows(), n = B.cols();
  detail::require(A.cols() == nr, std::string(w) + ": A must be square, got " + std::to_string(A.rows()) + " x " +
                                      std::to_string(A.cols()),
                  "A");
  detail::require(B.rows() == nr, std::string(w) + ": B must have " + std::to_string(nr) + " rows (A's), got " +
                                      std::to_string(B.rows()),
                  "B");
  detail::require(Kx.rows() == n && Kx.cols() == nr, std::string(w) + ": Kx must be " + std::to_string(n) + " x " +
                                                         std::to_string(nr) + ", got " + std::to_string(Kx.rows()) +
                                                         " x " + std::to_string(Kx.cols()),
                  "Kx");
  if (delay_steps == 0) return A - B * Kx;
  const Eigen::Index d = delay_steps, size = nr + d * n;
  MatX Z = MatX::Zero(size, size);
  Z.topLeftCorner(nr, nr) = A;
  Z.block(0, nr + (d - 1) * n, nr, n) = B;  // the command of step k - d acts on [t_k, t_k+1)
  Z.block(nr, 0, n, nr) = -Kx;             // u_k enters the first slot
  for (Eigen::Index j = 1; j < d; ++j)      // slot j - 1 moves to slot j
    Z.block(nr + j * n, nr + (j - 1) * n, n, n).setIdentity();
  return Z;
}

Scalar delayed_loop_spectral_radius(const MatX& A, const MatX& B, const MatX& Kx, int delay_steps) {
  const MatX Z = delayed_loop_matrix(A, B, Kx, delay_steps);
  if (Z.rows() == 0) return 0;
  const Eigen::EigenSolver<MatX> es(Z, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

int delay_margin_steps(const MatX& A, const MatX& B, const MatX& Kx, int max_delay_steps) {
  detail::require(max_delay_steps >= 0,
                  "delay_margin_steps: max_delay_steps must be >= 0, got " + std::to_string(max_delay_steps),
                  "max_delay_steps");
  int margin = -1;
  for (int d = 0; d <= max_delay_steps; ++d) {
    if (!(delayed_loop_spectral_radius(A, B, Kx, d) < 1)) break;
    margin = d;
  }
  return margin;
}

}  // namespace finger_lq
