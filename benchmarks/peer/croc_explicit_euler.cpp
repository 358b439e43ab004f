// The Crocoddyl side of compare_ilqr.py: Crocoddyl 3.2.1's SolverDDP on finger_lq's free-phase problem,
// the SAME discrete problem as bench_ilqr --peer (issue 16). Figures, never assertions.
//
//   x_{k+1} = x_k + dt F(x_k, u_k)       explicit Euler, as finger_lq's EulerChainModel (eq. 8)
//   J = sum_k 1/2 dt r |u_k|^2 + 1/2 |x_N - x*|^2     quadratic_cost.hpp's terminal_and_effort, r = 1e-4
//
// with F from Crocoddyl's DifferentialActionModelFreeFwdDynamics (pinocchio::aba and its analytic
// derivatives) on a Pinocchio chain of point masses at the distal ends. Crocoddyl's own
// IntegratedActionModelEuler is semi-implicit (q' = q + dt v'): another discrete problem, so the
// integrated model here overrides its calc/calcDiff with the explicit scheme and keeps everything else.
//
//   croc_explicit_euler --solve n start th_stop max_iter reps [w]   one key=value line: each solve's time,
//                          iterations, cost and cost history (start: paper or second; n = 3, 6 or 12; w: a
//                          running velocity weight, 1/2 dt w |v_k|^2 per step, as bench_ilqr's; default 0)
//   croc_explicit_euler --check n      M(q) and F(x, u) at bench_ilqr --peer-check's three states
//
// The solver is set up as its users tune it for this problem: reg_min = init_reg = 1e-20. Crocoddyl's
// default reg_min 1e-9 adds 1e-9 I to Q_uu, whose running part is dt r = 1e-7, so it damps every step
// and the solver crawls; th_stop (on sum_k |Q_u,k|^2, absolute) is the caller's.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <vector>

#include <crocoddyl/core/activations/weighted-quadratic.hpp>
#include <crocoddyl/core/costs/cost-sum.hpp>
#include <crocoddyl/core/costs/residual.hpp>
#include <crocoddyl/core/integrator/euler.hpp>
#include <crocoddyl/core/optctrl/shooting.hpp>
#include <crocoddyl/core/residuals/control.hpp>
#include <crocoddyl/core/solvers/ddp.hpp>
#include <crocoddyl/multibody/actions/free-fwddyn.hpp>
#include <crocoddyl/multibody/actuations/full.hpp>
#include <crocoddyl/multibody/residuals/state.hpp>
#include <crocoddyl/multibody/states/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/multibody/model.hpp>

namespace {
const double deg = M_PI / 180.0;
const double dt = 1e-3, effort = 1e-4;
const int horizon = 500;

//! Crocoddyl's Euler integrated model with the explicit scheme: q' = q + dt v, v' = v + dt a(q, v, u).
class ExplicitEuler : public crocoddyl::IntegratedActionModelEuler {
 public:
  using Base = crocoddyl::IntegratedActionModelEuler;
  using Data = crocoddyl::IntegratedActionDataEuler;
  using Base::Base;
  using Base::calc;
  using Base::calcDiff;

  void calc(const std::shared_ptr<crocoddyl::ActionDataAbstract>& data, const Eigen::Ref<const Eigen::VectorXd>& x,
            const Eigen::Ref<const Eigen::VectorXd>& u) override {
    const std::size_t nv = differential_->get_state()->get_nv();
    Data* d = static_cast<Data*>(data.get());
    control_->calc(d->control, 0., u);
    differential_->calc(d->differential, x, d->control->w);
    d->dx.head(nv) = x.tail(nv) * time_step_;  // the semi-implicit model adds a dt^2 here
    d->dx.tail(nv) = d->differential->xout * time_step_;
    differential_->get_state()->integrate(x, d->dx, d->xnext);
    d->cost = time_step_ * d->differential->cost;
  }

  void calcDiff(const std::shared_ptr<crocoddyl::ActionDataAbstract>& data, const Eigen::Ref<const Eigen::VectorXd>& x,
                const Eigen::Ref<const Eigen::VectorXd>& u) override {
    const std::size_t nv = state_->get_nv();
    Data* d = static_cast<Data*>(data.get());
    control_->calc(d->control, 0., u);
    differential_->calcDiff(d->differential, x, d->control->w);
    control_->multiplyByJacobian(d->control, d->differential->Fu, d->da_du);
    d->Fx.topRows(nv).setZero();
    d->Fx.bottomRows(nv).noalias() = d->differential->Fx * time_step_;
    d->Fx.topRightCorner(nv, nv).diagonal().array() += time_step_;
    d->Fu.topRows(nv).setZero();
    d->Fu.bottomRows(nv).noalias() = time_step_ * d->da_du;
    state_->JintegrateTransport(x, d->dx, d->Fx, crocoddyl::second);
    state_->Jintegrate(x, d->dx, d->Fx, d->Fx, crocoddyl::first, crocoddyl::addto);
    state_->JintegrateTransport(x, d->dx, d->Fu, crocoddyl::second);
    d->Lx.noalias() = time_step_ * d->differential->Lx;
    d->Lu.noalias() = time_step_ * d->differential->Lu;
    d->Lxx.noalias() = time_step_ * d->differential->Lxx;
    d->Lxu.noalias() = time_step_ * d->differential->Lxu;
    d->Luu.noalias() = time_step_ * d->differential->Luu;
  }
};

//! bench_ilqr.cpp's Problem: the paper's finger (or a uniform chain for n = 6), start and target at rest.
struct Setup {
  Eigen::VectorXd lengths, masses, x0, target;
};

Setup setup(int n, bool second) {
  Setup s;
  s.x0 = Eigen::VectorXd::Zero(2 * n);
  s.target = Eigen::VectorXd::Zero(2 * n);
  if (n == 3) {
    s.lengths = Eigen::Vector3d(0.06, 0.06, 0.05);
    s.masses = Eigen::Vector3d(0.05, 0.05, 0.03);
    if (second)
      s.x0.head(3) << 70 * deg, 45 * deg, 20 * deg;
    else
      s.x0.head(3) << 78.41 * deg, 28.04 * deg, 28.09 * deg;
    s.target.head(3) << 60 * deg, 30 * deg, 36.8699 * deg;
  } else {
    s.lengths = Eigen::VectorXd::Constant(n, 0.17 / n);
    s.masses = Eigen::VectorXd::Constant(n, 0.13 / n);
    for (int i = 0; i < n; ++i) {
      s.x0[i] = (i == 0 ? 78.41 : 28.0 * 3 / n) * deg;
      s.target[i] = (i == 0 ? 60.0 : 33.0 * 3 / n) * deg;
    }
  }
  return s;
}

//! A planar chain of revolute z joints, link i a point mass m_i at its distal end, no gravity.
std::shared_ptr<pinocchio::Model> chain(const Setup& s) {
  auto model = std::make_shared<pinocchio::Model>();
  pinocchio::JointIndex parent = 0;
  pinocchio::SE3 placement = pinocchio::SE3::Identity();
  for (int i = 0; i < s.lengths.size(); ++i) {
    const auto j = model->addJoint(parent, pinocchio::JointModelRZ(), placement, "joint" + std::to_string(i));
    model->appendBodyToJoint(
        j, pinocchio::Inertia(s.masses[i], Eigen::Vector3d(s.lengths[i], 0, 0), Eigen::Matrix3d::Zero()),
        pinocchio::SE3::Identity());
    parent = j;
    placement = pinocchio::SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(s.lengths[i], 0, 0));
  }
  model->gravity.setZero();
  return model;
}

struct Peer {
  std::shared_ptr<crocoddyl::StateMultibody> state;
  std::shared_ptr<crocoddyl::ShootingProblem> problem;
};

Peer peer(const Setup& s, double velocity_weight = 0) {
  using namespace crocoddyl;
  Peer p;
  p.state = std::make_shared<StateMultibody>(chain(s));
  auto actuation = std::make_shared<ActuationModelFull>(p.state);
  const std::size_t nu = actuation->get_nu();
  // Running: 1/2 r |u|^2 per second (the integrated model multiplies by dt); terminal 1/2 |x - x*|^2.
  auto running = std::make_shared<CostModelSum>(p.state, nu);
  auto effort_residual = std::make_shared<ResidualModelControl>(p.state, nu);
  running->addCost("effort", std::make_shared<CostModelResidual>(p.state, effort_residual), effort);
  if (velocity_weight > 0) {  // bench_ilqr's running velocity weight w: 1/2 w |v|^2 per second
    Eigen::VectorXd w = Eigen::VectorXd::Zero(2 * static_cast<Eigen::Index>(nu));
    w.tail(nu).setConstant(velocity_weight);
    auto velocity_residual = std::make_shared<ResidualModelState>(p.state, Eigen::VectorXd::Zero(2 * nu), nu);
    running->addCost("velocity",
                     std::make_shared<CostModelResidual>(p.state, std::make_shared<ActivationModelWeightedQuad>(w),
                                                         velocity_residual),
                     1.0);
  }
  auto terminal = std::make_shared<CostModelSum>(p.state, nu);
  auto target_residual = std::make_shared<ResidualModelState>(p.state, s.target, nu);
  terminal->addCost("target", std::make_shared<CostModelResidual>(p.state, target_residual), 1.0);
  auto run_model = std::make_shared<ExplicitEuler>(
      std::make_shared<DifferentialActionModelFreeFwdDynamics>(p.state, actuation, running), dt);
  auto term_model = std::make_shared<ExplicitEuler>(
      std::make_shared<DifferentialActionModelFreeFwdDynamics>(p.state, actuation, terminal), 0.0);
  std::vector<std::shared_ptr<ActionModelAbstract>> models(horizon, run_model);
  p.problem = std::make_shared<ShootingProblem>(s.x0, models, term_model);
  p.problem->set_nthreads(1);  // finger_lq is single-threaded
  return p;
}

//! This thread's CPU time [ms]: on the loaded shared machine it leaves out the time the solve waits for a core.
double thread_cpu_ms() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

//! The cost after each iteration (Crocoddyl calls its callbacks once per iteration, after the step).
struct History : crocoddyl::CallbackAbstract {
  std::vector<double> costs;
  void operator()(crocoddyl::SolverAbstract& solver) override { costs.push_back(solver.get_cost()); }
};

int solve(int n, bool second, double th_stop, int max_iter, int reps, double velocity_weight) {
  const Setup s = setup(n, second);
  Peer p = peer(s, velocity_weight);
  crocoddyl::SolverDDP solver(p.problem);
  solver.set_th_stop(th_stop);
  solver.set_reg_min(1e-20);
  const std::vector<Eigen::VectorXd> xs(horizon + 1, s.x0), us(horizon, Eigen::VectorXd::Zero(n));
  std::vector<double> ms, cpu;
  for (int r = 0; r < reps; ++r) {
    const double c0 = thread_cpu_ms();
    const auto t0 = std::chrono::steady_clock::now();
    solver.solve(xs, us, max_iter, false, 1e-20);
    ms.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 1e3);
    cpu.push_back(thread_cpu_ms() - c0);
  }
  const double cost = solver.get_cost(), stop = solver.get_stop();
  // Once more with the history callback (outside the timed solves). The initial rollout's cost first:
  // zero torque from rest stays at rest, so it is the terminal cost of x0. The iterations are the
  // callback's calls (one per backward pass and step): get_iter() is one less when th_stop ends the
  // solve (it returns from inside its last iteration).
  auto history = std::make_shared<History>();
  history->costs.push_back(0.5 * (s.x0 - s.target).squaredNorm());
  solver.setCallbacks({history});
  solver.solve(xs, us, max_iter, false, 1e-20);
  if (solver.get_cost() != cost) std::fprintf(stderr, "croc_explicit_euler: the solves differ\n");
  std::printf("iters=%zu get_iter=%zu cost=%.17e stop=%.3e times_ms=", history->costs.size() - 1, solver.get_iter(),
              cost, stop);
  for (std::size_t i = 0; i < ms.size(); ++i) std::printf(i ? ",%.6f" : "%.6f", ms[i]);
  std::printf(" cpu_ms=");
  for (std::size_t i = 0; i < cpu.size(); ++i) std::printf(i ? ",%.6f" : "%.6f", cpu[i]);
  std::printf(" history=");
  for (std::size_t i = 0; i < history->costs.size(); ++i) std::printf(i ? ",%.17e" : "%.17e", history->costs[i]);
  std::printf("\n");
  return 0;
}

// M(q) (pinocchio::crba) and F(x, u) = (v, a) from the differential model at bench_ilqr --peer-check's states.
int check(int n) {
  const Setup s = setup(n, false);
  Peer p = peer(s);
  const auto& model = *p.state->get_pinocchio();
  pinocchio::Data data(model);
  auto dam = std::static_pointer_cast<crocoddyl::IntegratedActionModelAbstract>(p.problem->get_runningModels()[0])
                 ->get_differential();
  auto dd = dam->createData();
  for (int k = 0; k < 3; ++k) {
    Eigen::VectorXd x(2 * n), u(n);
    for (int i = 0; i < n; ++i) {
      x[i] = std::sin(1.0 + i + 2.0 * k);
      x[n + i] = 0.5 * std::cos(2.0 + i + k);
      u[i] = 0.01 * std::sin(3.0 + i * k);
    }
    Eigen::MatrixXd M = pinocchio::crba(model, data, x.head(n));
    M.triangularView<Eigen::StrictlyLower>() = M.transpose();
    dam->calc(dd, x, u);
    std::printf("M=");
    for (int i = 0; i < n * n; ++i) std::printf(i ? ",%.17e" : "%.17e", M(i / n, i % n));
    std::printf(" F=");
    for (int i = 0; i < n; ++i) std::printf(i ? ",%.17e" : "%.17e", x[n + i]);
    for (int i = 0; i < n; ++i) std::printf(",%.17e", dd->xout[i]);
    std::printf("\n");
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  if ((argc == 7 || argc == 8) && std::strcmp(argv[1], "--solve") == 0)
    return solve(std::atoi(argv[2]), std::strcmp(argv[3], "second") == 0, std::atof(argv[4]), std::atoi(argv[5]),
                 std::atoi(argv[6]), argc == 8 ? std::atof(argv[7]) : 0.0);
  if (argc == 3 && std::strcmp(argv[1], "--check") == 0) return check(std::atoi(argv[2]));
  std::fprintf(stderr, "usage: croc_explicit_euler --solve n paper|second th_stop max_iter reps [w] | --check n\n");
  return 2;
}
