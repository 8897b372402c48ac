#include "flyshift/optimal/interior_point.hpp"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace flyshift::optimal {

namespace {

constexpr double kArmijo = 1e-4;
constexpr double kBarrierSolved = 10.0;     // kappa_epsilon: barrier problem solved at kappa mu
constexpr double kMultiplierScale = 100.0;  // s_max of IPOPT's scaled dual infeasibility
constexpr double kSigmaSafeguard = 1e10;    // z stays within [mu/(k d), k mu/d]
constexpr int kMaxBacktracks = 40;

struct Bounds {
  std::vector<bool> fixed, lower, upper;
};

Bounds classify(const BlockNlp& nlp) {
  const int n = nlp.variable_count();
  Bounds b{std::vector<bool>(static_cast<std::size_t>(n)),
           std::vector<bool>(static_cast<std::size_t>(n)),
           std::vector<bool>(static_cast<std::size_t>(n))};
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    b.fixed[k] = nlp.lower(i) == nlp.upper(i);
    b.lower[k] = !b.fixed[k] && std::isfinite(nlp.lower(i));
    b.upper[k] = !b.fixed[k] && std::isfinite(nlp.upper(i));
  }
  return b;
}

// The barrier function's value and gradient (cost part excluded).
double barrier(const BlockNlp& nlp, const Bounds& b, const Eigen::VectorXd& x, double mu) {
  double value = 0.0;
  for (int i = 0; i < x.size(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (b.lower[k]) value -= mu * std::log(x(i) - nlp.lower(i));
    if (b.upper[k]) value -= mu * std::log(nlp.upper(i) - x(i));
  }
  return value;
}

}  // namespace

InteriorPointReport solve_interior_point(const BlockNlp& nlp, Eigen::VectorXd& x,
                                         const InteriorPointOptions& options,
                                         Eigen::VectorXd* lambda_out) {
  const int n = nlp.variable_count();
  const int m = nlp.constraint_count();
  const Bounds b = classify(nlp);
  const Eigen::VectorXd& lo = nlp.lower;
  const Eigen::VectorXd& up = nlp.upper;

  // Start strictly inside the bounds (IPOPT's bound push), fixed variables at their value.
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (b.fixed[k]) {
      x(i) = lo(i);
      continue;
    }
    const double range = b.lower[k] && b.upper[k] ? up(i) - lo(i) : kInfinity;
    if (b.lower[k]) {
      x(i) = std::max(x(i), lo(i) + std::min(options.bound_push * std::max(1.0, std::abs(lo(i))),
                                             0.25 * range));
    }
    if (b.upper[k]) {
      x(i) = std::min(x(i), up(i) - std::min(options.bound_push * std::max(1.0, std::abs(up(i))),
                                             0.25 * range));
    }
  }

  double mu = options.mu_initial;
  Eigen::VectorXd z_l = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd z_u = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (b.lower[k]) z_l(i) = mu / (x(i) - lo(i));
    if (b.upper[k]) z_u(i) = mu / (up(i) - x(i));
  }
  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(m);
  double nu = 1.0;            // l1 penalty of the merit function, never decreased
  double last_delta_w = 0.0;  // the last inertia correction, where the next search starts
  InteriorPointReport report;

  for (int iteration = 0; iteration <= options.max_iterations; ++iteration) {
    const NlpEvaluation e = evaluate_with_derivatives(nlp, x);
    Eigen::VectorXd dual = e.gradient + e.jacobian.transpose() * lambda - z_l + z_u;
    Eigen::VectorXd d_l = Eigen::VectorXd::Constant(n, kInfinity);  // distances to bounds
    Eigen::VectorXd d_u = Eigen::VectorXd::Constant(n, kInfinity);
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (b.fixed[k]) dual(i) = 0.0;
      if (b.lower[k]) d_l(i) = x(i) - lo(i);
      if (b.upper[k]) d_u(i) = up(i) - x(i);
    }
    auto complementarity = [&](double target) {
      double worst = 0.0;
      for (int i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (b.lower[k]) worst = std::max(worst, std::abs(d_l(i) * z_l(i) - target));
        if (b.upper[k]) worst = std::max(worst, std::abs(d_u(i) * z_u(i) - target));
      }
      return worst;
    };
    const double multipliers =
        (lambda.lpNorm<1>() + z_l.lpNorm<1>() + z_u.lpNorm<1>()) / std::max(1, n + m);
    const double s_d = std::max(kMultiplierScale, multipliers) / kMultiplierScale;
    const double s_c =
        std::max(kMultiplierScale, (z_l.lpNorm<1>() + z_u.lpNorm<1>()) / std::max(1, n)) /
        kMultiplierScale;
    report.iterations = iteration;
    report.cost = e.cost;
    report.dual_infeasibility = dual.lpNorm<Eigen::Infinity>() / s_d;
    report.primal_infeasibility = m > 0 ? e.constraints.lpNorm<Eigen::Infinity>() : 0.0;
    report.complementarity = complementarity(0.0) / s_c;
    report.mu = mu;
    if (options.verbose) {
      std::fprintf(stderr,
                   "ip %3d  f %.8e  dual %.2e  primal %.2e  compl %.2e  mu %.1e  step %.2e\n",
                   iteration, e.cost, report.dual_infeasibility, report.primal_infeasibility,
                   report.complementarity, mu, report.last_step_norm);
    }
    if (std::max({report.dual_infeasibility, report.primal_infeasibility,
                  report.complementarity}) <= options.tolerance) {
      report.converged = true;
      break;
    }
    if (iteration == options.max_iterations) break;
    // Barrier problem solved well enough: decrease mu (superlinearly, as IPOPT).
    const double mu_min = options.tolerance / 10.0;
    while (mu > mu_min && std::max({report.dual_infeasibility, report.primal_infeasibility,
                                    complementarity(mu) / s_c}) <= kBarrierSolved * mu) {
      mu = std::max(mu_min, std::min(0.2 * mu, std::pow(mu, 1.5)));
    }

    // Newton step on the barrier KKT conditions.
    const Eigen::SparseMatrix<double> H = lagrangian_hessian(nlp, x, lambda);
    Eigen::VectorXd sigma = Eigen::VectorXd::Zero(n);
    Eigen::VectorXd barrier_gradient = e.gradient;
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (b.lower[k]) {
        sigma(i) += z_l(i) / d_l(i);
        barrier_gradient(i) -= mu / d_l(i);
      }
      if (b.upper[k]) {
        sigma(i) += z_u(i) / d_u(i);
        barrier_gradient(i) += mu / d_u(i);
      }
      if (b.fixed[k]) barrier_gradient(i) = 0.0;
    }
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(static_cast<std::size_t>(H.nonZeros() + 2 * e.jacobian.nonZeros() + n + m));
    for (int column = 0; column < H.outerSize(); ++column) {
      for (Eigen::SparseMatrix<double>::InnerIterator it(H, column); it; ++it) {
        if (b.fixed[static_cast<std::size_t>(it.row())] ||
            b.fixed[static_cast<std::size_t>(it.col())]) {
          continue;
        }
        triplets.emplace_back(static_cast<int>(it.row()), static_cast<int>(it.col()), it.value());
      }
    }
    for (int column = 0; column < e.jacobian.outerSize(); ++column) {
      if (b.fixed[static_cast<std::size_t>(column)]) continue;
      for (Eigen::SparseMatrix<double>::InnerIterator it(e.jacobian, column); it; ++it) {
        triplets.emplace_back(n + static_cast<int>(it.row()), column, it.value());
      }
    }
    // Inertia correction (IPOPT's): the step is a descent direction only if the KKT matrix
    // has n positive and m negative eigenvalues, i.e. the Hessian is positive definite on
    // the constraints' null space. Without pivoting, LDL^T's D has the matrix's inertia
    // (Sylvester); too few positive pivots: add delta_w I to the Hessian and refactor.
    const double delta_c = 1e-9;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> lu;
    Eigen::SparseMatrix<double> K;
    bool factored = false;
    double delta_w = 0.0;
    for (int attempt = 0; attempt < 40 && !factored; ++attempt) {
      std::vector<Eigen::Triplet<double>> all = triplets;
      for (int i = 0; i < n; ++i) {
        all.emplace_back(i, i, b.fixed[static_cast<std::size_t>(i)] ? 1.0 : sigma(i) + delta_w);
      }
      for (int j = 0; j < m; ++j)
        all.emplace_back(n + j, n + j, -delta_c);
      K.resize(n + m, n + m);
      K.setFromTriplets(all.begin(), all.end());
      lu.compute(K);
      if (lu.info() == Eigen::Success) {
        const Eigen::VectorXd D = lu.vectorD();
        const auto positive = (D.array() > 0.0).count();
        const auto negative = (D.array() < 0.0).count();
        factored = positive == n && negative == m;
      }
      if (!factored) {
        delta_w = delta_w == 0.0
                      ? (last_delta_w == 0.0 ? 1e-4 : std::max(1e-20, last_delta_w / 3.0))
                      : delta_w * (last_delta_w == 0.0 ? 100.0 : 8.0);
      }
    }
    if (!factored) break;
    last_delta_w = delta_w;
    Eigen::VectorXd rhs(n + m);
    rhs.head(n) = -barrier_gradient;
    rhs.tail(m) = -e.constraints;
    // delta_c only keeps LDL^T without pivoting away from zero pivots: iterative refinement
    // against the unregularised matrix removes its bias (A dx = -c exactly, however large
    // the multipliers).
    auto solve_kkt = [&](const Eigen::VectorXd& r) {
      Eigen::VectorXd s = lu.solve(r);
      for (int refinement = 0; refinement < 3; ++refinement) {
        Eigen::VectorXd residual = r - K.selfadjointView<Eigen::Lower>() * s;
        residual.tail(m) -= delta_c * s.tail(m);
        s += lu.solve(residual);
      }
      return s;
    };
    const Eigen::VectorXd solution = solve_kkt(rhs);
    if (!solution.allFinite()) break;
    const Eigen::VectorXd dx = solution.head(n);
    const Eigen::VectorXd lambda_new = solution.tail(m);

    const double tau = std::max(0.99, 1.0 - mu);
    auto max_step = [&](const Eigen::VectorXd& direction) {
      double alpha = 1.0;
      for (int i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (b.lower[k] && direction(i) < 0.0) alpha = std::min(alpha, -tau * d_l(i) / direction(i));
        if (b.upper[k] && direction(i) > 0.0) alpha = std::min(alpha, tau * d_u(i) / direction(i));
      }
      return alpha;
    };
    Eigen::VectorXd dz_l = Eigen::VectorXd::Zero(n);
    Eigen::VectorXd dz_u = Eigen::VectorXd::Zero(n);
    double alpha_z = 1.0;
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (b.lower[k]) {
        dz_l(i) = mu / d_l(i) - z_l(i) - z_l(i) / d_l(i) * dx(i);
        if (dz_l(i) < 0.0) alpha_z = std::min(alpha_z, -tau * z_l(i) / dz_l(i));
      }
      if (b.upper[k]) {
        dz_u(i) = mu / d_u(i) - z_u(i) + z_u(i) / d_u(i) * dx(i);
        if (dz_u(i) < 0.0) alpha_z = std::min(alpha_z, -tau * z_u(i) / dz_u(i));
      }
    }

    // Line search on the l1 merit function, with one second-order correction of the full
    // step (against the Maratos effect: a full Newton step that the curved constraints
    // make look worse in the merit function).
    nu = std::max(nu, 1.1 * lambda_new.lpNorm<Eigen::Infinity>() + 1e-3);
    const double violation = e.constraints.lpNorm<1>();
    const double merit = e.cost + barrier(nlp, b, x, mu) + nu * violation;
    const double slope = barrier_gradient.dot(dx) - nu * violation;
    auto merit_at = [&](const Eigen::VectorXd& point, Eigen::VectorXd* c) {
      const double cost = evaluate_cost(nlp, point, c);
      return cost + barrier(nlp, b, point, mu) + nu * c->lpNorm<1>();
    };
    double alpha = max_step(dx);
    Eigen::VectorXd step = dx;
    Eigen::VectorXd c_trial;
    bool accepted = false;
    const double alpha_first = alpha;
    Eigen::VectorXd trial = x + alpha * dx;
    if (merit_at(trial, &c_trial) <= merit + kArmijo * alpha * slope) {
      accepted = true;
    } else if (m > 0) {
      Eigen::VectorXd soc_rhs(n + m);
      soc_rhs.head(n) = -barrier_gradient;
      soc_rhs.tail(m) = -(alpha_first * e.constraints + c_trial);
      const Eigen::VectorXd soc = solve_kkt(soc_rhs);
      if (soc.allFinite()) {
        const Eigen::VectorXd soc_dx = soc.head(n);
        const double alpha_soc = max_step(soc_dx);
        trial = x + alpha_soc * soc_dx;
        if (merit_at(trial, &c_trial) <= merit + kArmijo * alpha_first * slope) {
          accepted = true;
          step = soc_dx;
          alpha = alpha_soc;
        }
      }
    }
    for (int k = 0; k < kMaxBacktracks && !accepted; ++k) {
      alpha *= 0.5;
      trial = x + alpha * dx;
      accepted = merit_at(trial, &c_trial) <= merit + kArmijo * alpha * slope;
    }
    // A failed search still moves by the smallest step: the next iteration's Hessian and
    // multipliers differ, and the report tells if it never recovers.
    x += alpha * step;
    lambda += alpha * (lambda_new - lambda);
    z_l += alpha_z * dz_l;
    z_u += alpha_z * dz_u;
    report.last_step_norm = (alpha * step).lpNorm<Eigen::Infinity>();
    if (options.verbose)
      std::fprintf(stderr,
                   "   alpha %.2e of %.2e  alpha_z %.2e  delta_w %.1e  nu %.2e accepted %d\n",
                   alpha, alpha_first, alpha_z, delta_w, nu, accepted ? 1 : 0);
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (b.lower[k]) {
        const double d = x(i) - lo(i);
        z_l(i) = std::clamp(z_l(i), mu / (kSigmaSafeguard * d), kSigmaSafeguard * mu / d);
      }
      if (b.upper[k]) {
        const double d = up(i) - x(i);
        z_u(i) = std::clamp(z_u(i), mu / (kSigmaSafeguard * d), kSigmaSafeguard * mu / d);
      }
    }
  }
  if (lambda_out != nullptr) *lambda_out = lambda;
  return report;
}

}  // namespace flyshift::optimal
