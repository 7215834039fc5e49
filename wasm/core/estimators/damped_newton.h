// One damped-Newton (Levenberg-Marquardt) driver for every iterative geometric fit: the
// geometric and cylinder axis fits (fitting.cpp, 4 parameters) and the geometric sphere fit
// (sphere_fits.cpp, 3 parameters).
//
// Levenberg (1944), Marquardt (1963): each step solves (H + lambda D) dx = -g with D = diag(J^T J)
// (Marquardt's scaling, floored at kDampingFloor times its largest entry), where H is the exact
// Hessian of the cost / 2 when H + lambda D is positive definite, else the Gauss-Newton J^T J.
// A step that lowers the cost is accepted and lambda shrinks tenfold; otherwise lambda grows
// tenfold. Converged when
//   - a step is below kRelativeStepTolerance (the problem's relative step measure), or
//   - an accepted step lowers the cost by at most `relativeTolerance` (relative) and is itself
//     below kConvergedStep (a small decrease alone leaves flat directions unsettled, to about
//     sqrt(tolerance); the step test makes the answer reproducible to round-off everywhere), or
//   - a rejected step's model promised less than `relativeTolerance` of the cost (the cost sits
//     at its round-off floor; the step is taken if it is equal to round-off, kCostRoundOff), or
//   - lambda exceeds kMaxDamping (no representable step lowers the cost), or the cost is 0.
// Problems that live on saddle-like valleys (kExtrapolateCreep: the cylinder fit on short arcs)
// extrapolate an undamped Gauss-Newton step that gained more than kPessimisticModel times its
// model's promise, doubling it while the cost keeps falling (each evaluation is an iteration).
//
// The shape follows Eigen's unsupported LevenbergMarquardt module: a problem object with the
// model evaluation and the chart, the tolerances in one place.
//   struct Problem {
//     using State = ...;                                       // the parameters' base point
//     static constexpr bool kExtrapolateCreep = ...;
//     void evaluate(const State&, QuadraticModel<N>&);         // cost, g = J^T e, J^T J, exact H
//     State step(const State&, const Eigen::Matrix<double, N, 1>& dx) const;  // chart at State
//     double relativeStep(const Eigen::Matrix<double, N, 1>& dx) const;       // dimensionless size
//   };
#pragma once
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <limits>

namespace jointfit {

/// The tolerances of the driver, for every fit.
namespace damped_newton {
constexpr double kInitialDamping = 1e-3;
/// Damping above this without a cost decrease: no representable step decreases the cost any
/// more, i.e. the fit sits at the minimum to round-off.
constexpr double kMaxDamping = 1e16;
/// Damping never shrinks below this.
constexpr double kMinDamping = 1e-15;
/// Marquardt's scaling diag(J^T J) is floored at this times its largest entry.
constexpr double kDampingFloor = 1e-12;
/// A step smaller than this (relative: radians for directions, data's RMS radius for points)
/// changes nothing representable: converged.
constexpr double kRelativeStepTolerance = 1e-12;
/// With a cost decrease below the tolerance, the accepted step must also be below this (relative).
constexpr double kConvergedStep = 1e-10;
/// Relative cost difference that counts as equal at the round-off floor.
constexpr double kCostRoundOff = 1e-13;
/// An accepted, (nearly) undamped Gauss-Newton step that lowered the cost by more than this
/// times the model's promise is extrapolated (kExtrapolateCreep problems): the model is too
/// pessimistic there.
constexpr double kPessimisticModel = 2.0;
/// Damping at or below this counts as undamped (for the extrapolation test).
constexpr double kUndampedLambda = 1e-9;
}  // namespace damped_newton

/// The local quadratic model of a least-squares cost (sum of squared residuals e) at a point.
template <int N>
struct QuadraticModel {
  double cost = 0;                                                           ///< sum e^2
  Eigen::Matrix<double, N, 1> g = Eigen::Matrix<double, N, 1>::Zero();       ///< J^T e
  Eigen::Matrix<double, N, N> gaussNewton = Eigen::Matrix<double, N, N>::Zero();  ///< J^T J
  Eigen::Matrix<double, N, N> newton = Eigen::Matrix<double, N, N>::Zero();  ///< J^T J + sum_i e_i Hess(e_i)
};

template <class State>
struct DampedNewtonOutcome {
  State state;
  double cost = 0;
  int iterations = 0;      ///< steps tried (extrapolations count)
  bool converged = false;
  double lastDecrease = std::numeric_limits<double>::infinity();  ///< of the last accepted step (relative)
};

template <int N, class Problem>
DampedNewtonOutcome<typename Problem::State> minimiseDampedNewton(Problem& problem, typename Problem::State state,
                                                                  int maxIterations, double relativeTolerance) {
  using namespace damped_newton;
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;
  using State = typename Problem::State;
  QuadraticModel<N> model, trialModel, extraModel;
  problem.evaluate(state, model);
  double lambda = kInitialDamping, lastDecrease = std::numeric_limits<double>::infinity();
  bool converged = !(model.cost > 0);  // an exact fit (or a non-finite cost, for the caller to catch)
  int it = 0;
  while (!converged && it < maxIterations) {
    ++it;
    const double floor = kDampingFloor * std::max(model.gaussNewton.diagonal().maxCoeff(), 1e-300);
    const Vector damping = lambda * model.gaussNewton.diagonal().cwiseMax(floor);
    const Matrix* H = &model.newton;
    Matrix Hd = *H;
    Hd.diagonal() += damping;
    Eigen::LDLT<Matrix> ldlt(Hd);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) {
      H = &model.gaussNewton;  // the exact Hessian is indefinite here: fall back to Gauss-Newton
      Hd = *H;
      Hd.diagonal() += damping;
      ldlt.compute(Hd);
    }
    const Vector dx = ldlt.solve(-model.g);
    if (!dx.allFinite()) break;
    // Decrease the (undamped) quadratic model promises for this step.
    const double predicted = -(model.g.dot(dx) + 0.5 * dx.dot(*H * dx));
    if (problem.relativeStep(dx) <= kRelativeStepTolerance) {
      converged = true;
      break;
    }
    State trial = problem.step(state, dx);
    problem.evaluate(trial, trialModel);
    if (trialModel.cost < model.cost) {
      const double before = model.cost;
      // An undamped Gauss-Newton step (indefinite exact Hessian) gained much more than its model
      // promised: it creeps along a saddle-like valley. Extrapolate along the step (doubling it)
      // while the cost keeps falling; each evaluation counts as an iteration.
      if (Problem::kExtrapolateCreep && H == &model.gaussNewton && lambda <= kUndampedLambda &&
          before - trialModel.cost > kPessimisticModel * predicted) {
        for (double f = 2; it < maxIterations; f *= 2) {
          ++it;
          State further = problem.step(state, f * dx);
          problem.evaluate(further, extraModel);
          if (!(extraModel.cost < trialModel.cost)) break;
          trial = further;
          trialModel = extraModel;
        }
      }
      lastDecrease = (before - trialModel.cost) / before;
      state = trial;
      model = trialModel;
      lambda = std::max(lambda * 0.1, kMinDamping);
      if ((lastDecrease <= relativeTolerance && problem.relativeStep(dx) <= kConvergedStep) || !(model.cost > 0))
        converged = true;
    } else {
      // Not lower, although the model promised less than the tolerance: the cost sits at its
      // round-off floor and cannot tell the points apart, but the gradient still can. Take the
      // step if the cost is equal to round-off (it is the Newton step of a converged iteration).
      if (predicted <= relativeTolerance * model.cost) {
        converged = true;
        if (trialModel.cost <= model.cost * (1 + kCostRoundOff)) {
          state = trial;
          model = trialModel;
        }
        break;
      }
      lambda *= 10;
      if (lambda > kMaxDamping) converged = true;  // no representable step lowers the cost
    }
  }
  DampedNewtonOutcome<State> out;
  out.state = state;
  out.cost = model.cost;
  out.iterations = it;
  out.converged = converged;
  out.lastDecrease = lastDecrease;
  return out;
}

}  // namespace jointfit
