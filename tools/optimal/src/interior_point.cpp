#include "flyshift/optimal/interior_point.hpp"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

namespace flyshift::optimal {

namespace {

// Wächter & Biegler (2006), §2 and Table 1 (IPOPT's defaults).
constexpr double kBarrierSolved = 10.0;     // kappa_epsilon: barrier problem solved at kappa mu
constexpr double kMultiplierScale = 100.0;  // s_max of the scaled dual infeasibility
constexpr double kSigmaSafeguard = 1e10;    // kappa_Sigma: z stays within [mu/(k d), k mu/d]
constexpr double kGammaTheta = 1e-5;        // filter margins
constexpr double kGammaPhi = 1e-8;
constexpr double kDelta =
    1.0;  // switching condition alpha (-grad phi dx)^s_phi > delta theta^s_theta
constexpr double kSTheta = 1.1;
constexpr double kSPhi = 2.3;
constexpr double kEtaPhi = 1e-8;                    // Armijo constant of an f-type step
constexpr double kGammaAlpha = 0.05;                // safety factor of the minimal step alpha_min
constexpr int kMaxSecondOrder = 4;                  // p_max second-order corrections
constexpr double kSecondOrderKappa = 0.99;          // each must reduce theta by this factor
constexpr double kThetaMaxFactor = 1e4;             // theta_max = 1e4 max(1, theta_0)
constexpr double kThetaMinFactor = 1e-4;            // theta_min = 1e-4 max(1, theta_0)
constexpr double kLeastSquaresMultiplierMax = 1e3;  // lambda_max of the multiplier reset
// The restoration phase (Gauss-Newton on the constraints, see restore()).
constexpr int kMaxRestorationIterations = 100;
constexpr double kRestorationRho = 1e-6;  // weight 1/(2 rho) of |c|_2^2 against the barrier
constexpr double kRestorationArmijo = 1e-4;
constexpr int kMaxBacktracks = 60;
constexpr double kDeltaC = 1e-9;  // the constraints' regularisation of LDL^T without pivoting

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

// The barrier function's value (cost part excluded).
double barrier(const BlockNlp& nlp, const Bounds& b, const Eigen::VectorXd& x, double mu) {
  double value = 0.0;
  for (int i = 0; i < x.size(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (b.lower[k]) value -= mu * std::log(x(i) - nlp.lower(i));
    if (b.upper[k]) value -= mu * std::log(nlp.upper(i) - x(i));
  }
  return value;
}

// Its gradient (zero on fixed variables).
Eigen::VectorXd barrier_gradient(const BlockNlp& nlp, const Bounds& b, const Eigen::VectorXd& x,
                                 double mu) {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(x.size());
  for (int i = 0; i < x.size(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (b.lower[k]) g(i) -= mu / (x(i) - nlp.lower(i));
    if (b.upper[k]) g(i) += mu / (nlp.upper(i) - x(i));
  }
  return g;
}

// The largest alpha in (0, 1] with x + alpha dx at least (1 - tau) of the way from the
// bounds (the fraction-to-the-boundary rule).
double max_step(const BlockNlp& nlp, const Bounds& b, const Eigen::VectorXd& x,
                const Eigen::VectorXd& dx, double tau) {
  double alpha = 1.0;
  for (int i = 0; i < x.size(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (b.lower[k] && dx(i) < 0.0) alpha = std::min(alpha, -tau * (x(i) - nlp.lower(i)) / dx(i));
    if (b.upper[k] && dx(i) > 0.0) alpha = std::min(alpha, tau * (nlp.upper(i) - x(i)) / dx(i));
  }
  return alpha;
}

// The symmetric KKT matrix [H + D + delta_w I, A^T; A, -delta_c I] (fixed variables: an
// identity row), factored by LDL^T without pivoting, so that D's signs are the matrix's
// inertia (Sylvester). With `correct_inertia`, delta_w grows (IPOPT's rule) until the
// inertia is (n, m, 0): the Hessian is then positive definite on the constraints' null
// space and the step a descent direction.
class KktSystem {
 public:
  KktSystem(const Bounds& bounds, const Eigen::SparseMatrix<double>* hessian,
            const Eigen::SparseMatrix<double>& jacobian, const Eigen::VectorXd& diagonal,
            double delta_c)
      : n_(static_cast<int>(diagonal.size())),
        m_(static_cast<int>(jacobian.rows())),
        delta_c_(delta_c),
        diagonal_(diagonal),
        fixed_(bounds.fixed) {
    if (hessian != nullptr) {
      for (int column = 0; column < hessian->outerSize(); ++column) {
        for (Eigen::SparseMatrix<double>::InnerIterator it(*hessian, column); it; ++it) {
          if (fixed_[static_cast<std::size_t>(it.row())] ||
              fixed_[static_cast<std::size_t>(it.col())]) {
            continue;
          }
          triplets_.emplace_back(static_cast<int>(it.row()), static_cast<int>(it.col()),
                                 it.value());
        }
      }
    }
    for (int column = 0; column < jacobian.outerSize(); ++column) {
      if (fixed_[static_cast<std::size_t>(column)]) continue;
      for (Eigen::SparseMatrix<double>::InnerIterator it(jacobian, column); it; ++it) {
        triplets_.emplace_back(n_ + static_cast<int>(it.row()), column, it.value());
      }
    }
  }

  // Factors with delta_w I added; true if the inertia is right.
  bool factor(double delta_w) {
    std::vector<Eigen::Triplet<double>> all = triplets_;
    for (int i = 0; i < n_; ++i) {
      all.emplace_back(i, i, fixed_[static_cast<std::size_t>(i)] ? 1.0 : diagonal_(i) + delta_w);
    }
    for (int j = 0; j < m_; ++j)
      all.emplace_back(n_ + j, n_ + j, -delta_c_);
    matrix_.resize(n_ + m_, n_ + m_);
    matrix_.setFromTriplets(all.begin(), all.end());
    ldlt_.compute(matrix_);
    if (ldlt_.info() != Eigen::Success) return false;
    const Eigen::VectorXd d = ldlt_.vectorD();
    return (d.array() > 0.0).count() == n_ && (d.array() < 0.0).count() == m_;
  }

  // IPOPT's inertia correction, starting from the last successful delta_w.
  bool factor_with_inertia_correction(double& last_delta_w) {
    double delta_w = 0.0;
    for (int attempt = 0; attempt < 40; ++attempt) {
      if (factor(delta_w)) {
        last_delta_w = delta_w;
        delta_w_ = delta_w;
        return true;
      }
      delta_w = delta_w == 0.0 ? (last_delta_w == 0.0 ? 1e-4 : std::max(1e-20, last_delta_w / 3.0))
                               : delta_w * (last_delta_w == 0.0 ? 100.0 : 8.0);
    }
    return false;
  }

  // Solves K s = r; `refine_against` removes the regularisation's bias by iterative
  // refinement against the matrix with that (2,2) block (0: A dx = -c exactly however
  // large the multipliers).
  [[nodiscard]] Eigen::VectorXd solve(const Eigen::VectorXd& r, double refine_against) const {
    Eigen::VectorXd s = ldlt_.solve(r);
    for (int refinement = 0; refinement < 3; ++refinement) {
      Eigen::VectorXd residual = r - matrix_.selfadjointView<Eigen::Lower>() * s;
      residual.tail(m_) -= (delta_c_ - refine_against) * s.tail(m_);
      s += ldlt_.solve(residual);
    }
    return s;
  }

  [[nodiscard]] double delta_w() const { return delta_w_; }

 private:
  int n_;
  int m_;
  double delta_c_;
  double delta_w_ = 0.0;
  Eigen::VectorXd diagonal_;
  std::vector<bool> fixed_;
  std::vector<Eigen::Triplet<double>> triplets_;
  Eigen::SparseMatrix<double> matrix_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt_;
};

// The filter: pairs (theta, phi) with their margins already applied; a point is acceptable
// if, against every entry, it has less infeasibility or less barrier objective.
class Filter {
 public:
  [[nodiscard]] bool acceptable(double theta, double phi) const {
    return std::all_of(entries_.begin(), entries_.end(), [&](const std::pair<double, double>& e) {
      return theta < e.first || phi < e.second;
    });
  }
  void add(double theta, double phi) {
    std::erase_if(entries_, [&](const std::pair<double, double>& e) {
      return e.first >= theta && e.second >= phi;  // dominated by the new entry
    });
    entries_.emplace_back(theta, phi);
  }
  void clear() { entries_.clear(); }

 private:
  std::vector<std::pair<double, double>> entries_;
};

// The restoration phase: from x, reduce the constraint violation until the point is
// acceptable to the filter. Gauss-Newton (Levenberg-Marquardt) on
//   psi(x) = |c(x)|_2^2 / (2 rho) - mu sum log(bound distances),
// whose step solves [Sigma + zeta I, A^T; A, -rho I] [dx; y] = [-grad barrier; -c] with
// Sigma = mu / d^2 (the primal barrier's Hessian) and zeta = sqrt(mu) the proximal weight
// (IPOPT's restoration problem with its reference point moved to the current iterate);
// a backtracking Armijo search on psi and the fraction-to-the-boundary rule. Returns false
// if it stalls (a stationary point of the violation: the problem is locally infeasible)
// or runs out of iterations.
bool restore(const BlockNlp& nlp, const Bounds& b, Eigen::VectorXd& x, double mu,
             const Filter& filter, double theta_max, int& iterations, bool verbose) {
  const int n = nlp.variable_count();
  const double zeta = std::sqrt(mu);
  const double tau = std::max(0.99, 1.0 - mu);
  auto psi = [&](const Eigen::VectorXd& point, Eigen::VectorXd& c) {
    const double f = evaluate_cost(nlp, point, &c);
    return std::make_pair(f,
                          c.squaredNorm() / (2.0 * kRestorationRho) + barrier(nlp, b, point, mu));
  };
  for (int r = 0; r < kMaxRestorationIterations; ++r) {
    ++iterations;
    const NlpEvaluation e = evaluate_with_derivatives(nlp, x);
    const double theta = e.constraints.lpNorm<1>();
    const double phi = e.cost + barrier(nlp, b, x, mu);
    if (r > 0 && theta <= theta_max && filter.acceptable(theta, phi)) return true;
    Eigen::VectorXd diagonal = Eigen::VectorXd::Constant(n, zeta);
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (b.lower[k]) diagonal(i) += mu / std::pow(x(i) - nlp.lower(i), 2);
      if (b.upper[k]) diagonal(i) += mu / std::pow(nlp.upper(i) - x(i), 2);
    }
    KktSystem kkt(b, nullptr, e.jacobian, diagonal, kRestorationRho);
    if (!kkt.factor(0.0)) return false;
    const Eigen::VectorXd g_barrier = barrier_gradient(nlp, b, x, mu);
    Eigen::VectorXd rhs(n + e.constraints.size());
    rhs.head(n) = -g_barrier;
    rhs.tail(e.constraints.size()) = -e.constraints;
    const Eigen::VectorXd solution = kkt.solve(rhs, kRestorationRho);
    if (!solution.allFinite()) return false;
    const Eigen::VectorXd dx = solution.head(n);
    const Eigen::VectorXd gradient =
        e.jacobian.transpose() * e.constraints / kRestorationRho + g_barrier;
    const double slope = gradient.dot(dx);
    if (!(slope < 0.0)) return false;
    Eigen::VectorXd c;
    const double psi0 =
        e.constraints.squaredNorm() / (2.0 * kRestorationRho) + barrier(nlp, b, x, mu);
    double alpha = max_step(nlp, b, x, dx, tau);
    bool accepted = false;
    for (int k = 0; k < kMaxBacktracks && !accepted; ++k) {
      const auto [f, value] = psi(x + alpha * dx, c);
      accepted = std::isfinite(f) && std::isfinite(value) &&
                 value <= psi0 + kRestorationArmijo * alpha * slope;
      if (!accepted) alpha *= 0.5;
    }
    if (verbose) {
      std::fprintf(stderr, "  r %3d  theta %.2e  phi %.8e  alpha %.2e\n", r, theta, phi, alpha);
    }
    if (!accepted || (alpha * dx).lpNorm<Eigen::Infinity>() < 1e-14) return false;
    x += alpha * dx;
  }
  return false;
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
  auto centre_bound_multipliers = [&] {
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (b.lower[k]) z_l(i) = mu / (x(i) - lo(i));
      if (b.upper[k]) z_u(i) = mu / (up(i) - x(i));
    }
  };
  centre_bound_multipliers();
  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(m);
  double last_delta_w = 0.0;  // the last inertia correction, where the next search starts
  InteriorPointReport report;
  Filter filter;
  double theta_max = kInfinity;
  double theta_min = 0.0;
  int restoration_iterations = 0;
  bool reset_multipliers = m > 0;  // least-squares lambda at the start and after restoration

  for (int iteration = 0; iteration <= options.max_iterations; ++iteration) {
    NlpEvaluation e = evaluate_with_derivatives(nlp, x);
    if (iteration == 0) {
      const double theta0 = e.constraints.lpNorm<1>();
      theta_max = kThetaMaxFactor * std::max(1.0, theta0);
      theta_min = kThetaMinFactor * std::max(1.0, theta0);
    }
    Eigen::VectorXd d_l = Eigen::VectorXd::Constant(n, kInfinity);  // distances to bounds
    Eigen::VectorXd d_u = Eigen::VectorXd::Constant(n, kInfinity);
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (b.lower[k]) d_l(i) = x(i) - lo(i);
      if (b.upper[k]) d_u(i) = up(i) - x(i);
    }
    if (reset_multipliers) {
      // lambda minimising |grad f + A^T lambda - z_L + z_U|_2 (IPOPT's least-squares
      // estimate), discarded if larger than lambda_max: [I, A^T; A, 0] [w; lambda] = [-r; 0].
      reset_multipliers = false;
      KktSystem ls(b, nullptr, e.jacobian, Eigen::VectorXd::Ones(n), kDeltaC);
      if (ls.factor(0.0)) {
        Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + m);
        rhs.head(n) = -(e.gradient - z_l + z_u);
        for (int i = 0; i < n; ++i)
          if (b.fixed[static_cast<std::size_t>(i)]) rhs(i) = 0.0;
        const Eigen::VectorXd s = ls.solve(rhs, 0.0);
        const Eigen::VectorXd estimate = s.tail(m);
        lambda =
            estimate.allFinite() && estimate.lpNorm<Eigen::Infinity>() <= kLeastSquaresMultiplierMax
                ? estimate
                : Eigen::VectorXd::Zero(m);
      }
    }
    Eigen::VectorXd dual = e.gradient + e.jacobian.transpose() * lambda - z_l + z_u;
    for (int i = 0; i < n; ++i)
      if (b.fixed[static_cast<std::size_t>(i)]) dual(i) = 0.0;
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
    report.restoration_iterations = restoration_iterations;
    report.cost = e.cost;
    report.dual_infeasibility = dual.lpNorm<Eigen::Infinity>() / s_d;
    report.primal_infeasibility = m > 0 ? e.constraints.lpNorm<Eigen::Infinity>() : 0.0;
    report.complementarity = complementarity(0.0) / s_c;
    report.mu = mu;
    if (std::max({report.dual_infeasibility, report.primal_infeasibility,
                  report.complementarity}) <= options.tolerance) {
      report.converged = true;
      break;
    }
    if (iteration == options.max_iterations) break;
    // Barrier problem solved well enough: decrease mu (superlinearly, as IPOPT) and start
    // a new filter (its entries are values of the old barrier function).
    const double mu_min = options.tolerance / 10.0;
    while (mu > mu_min && std::max({report.dual_infeasibility, report.primal_infeasibility,
                                    complementarity(mu) / s_c}) <= kBarrierSolved * mu) {
      mu = std::max(mu_min, std::min(0.2 * mu, std::pow(mu, 1.5)));
      filter.clear();
    }

    // Newton step on the barrier KKT conditions.
    const Eigen::SparseMatrix<double> H = lagrangian_hessian(nlp, x, lambda);
    Eigen::VectorXd sigma = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (b.lower[k]) sigma(i) += z_l(i) / d_l(i);
      if (b.upper[k]) sigma(i) += z_u(i) / d_u(i);
    }
    Eigen::VectorXd g_phi = e.gradient + barrier_gradient(nlp, b, x, mu);
    for (int i = 0; i < n; ++i)
      if (b.fixed[static_cast<std::size_t>(i)]) g_phi(i) = 0.0;
    KktSystem kkt(b, &H, e.jacobian, sigma, kDeltaC);
    if (!kkt.factor_with_inertia_correction(last_delta_w)) break;
    Eigen::VectorXd rhs(n + m);
    rhs.head(n) = -g_phi;
    rhs.tail(m) = -e.constraints;
    const Eigen::VectorXd solution = kkt.solve(rhs, 0.0);
    if (!solution.allFinite()) break;
    const Eigen::VectorXd dx = solution.head(n);
    const Eigen::VectorXd lambda_new = solution.tail(m);

    const double tau = std::max(0.99, 1.0 - mu);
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

    // Filter line search (Wächter & Biegler 2006, Algorithm A, steps ): a trial
    // point is accepted if the filter accepts it and it either reduces the barrier
    // objective phi by Armijo (an f-type step, when the step promises enough decrease
    // against the infeasibility theta: the switching condition) or reduces theta or phi
    // by the filter's margins; non-f-type steps add the current point to the filter. A
    // rejected full step gets up to p_max second-order corrections (against the Maratos
    // effect); a step below alpha_min calls the restoration phase.
    const double theta = e.constraints.lpNorm<1>();
    const double phi = e.cost + barrier(nlp, b, x, mu);
    const double slope = g_phi.dot(dx);
    auto switching = [&](double alpha) {
      return slope < 0.0 && alpha * std::pow(-slope, kSPhi) > kDelta * std::pow(theta, kSTheta);
    };
    bool f_type = false;
    auto acceptable = [&](double alpha, double theta_trial, double phi_trial) {
      f_type = false;
      if (!std::isfinite(theta_trial) || !std::isfinite(phi_trial)) return false;
      if (theta_trial > theta_max || !filter.acceptable(theta_trial, phi_trial)) return false;
      if (theta <= theta_min && switching(alpha)) {
        f_type = phi_trial <= phi + kEtaPhi * alpha * slope;
        return f_type;
      }
      return theta_trial <= (1.0 - kGammaTheta) * theta || phi_trial <= phi - kGammaPhi * theta;
    };
    auto trial_values = [&](const Eigen::VectorXd& point, Eigen::VectorXd& c) {
      const double cost = evaluate_cost(nlp, point, &c);
      return std::make_pair(c.lpNorm<1>(), cost + barrier(nlp, b, point, mu));
    };
    double alpha_min = kGammaAlpha * kGammaTheta;
    if (slope < 0.0) {
      alpha_min = std::min(kGammaTheta, -kGammaPhi * theta / slope);
      if (theta <= theta_min) {
        alpha_min =
            std::min(alpha_min, kDelta * std::pow(theta, kSTheta) / std::pow(-slope, kSPhi));
      }
      alpha_min *= kGammaAlpha;
    }
    const double alpha_first = max_step(nlp, b, x, dx, tau);
    double alpha = alpha_first;
    Eigen::VectorXd step = dx;
    Eigen::VectorXd c_trial;
    bool accepted = false;
    bool corrected = false;
    while (!accepted && alpha >= alpha_min) {
      const auto [theta_trial, phi_trial] = trial_values(x + alpha * dx, c_trial);
      accepted = acceptable(alpha, theta_trial, phi_trial);
      if (!accepted && alpha == alpha_first && m > 0 && theta_trial >= theta) {
        // Second-order corrections: A dx_soc = -c_soc with c_soc accumulating the
        // constraints at the corrected trial points.
        Eigen::VectorXd c_soc = alpha_first * e.constraints + c_trial;
        double theta_previous = theta;
        double theta_soc = theta_trial;
        for (int p = 0; p < kMaxSecondOrder && !accepted; ++p) {
          if (p > 0 && theta_soc > kSecondOrderKappa * theta_previous) break;
          theta_previous = theta_soc;
          Eigen::VectorXd soc_rhs(n + m);
          soc_rhs.head(n) = -g_phi;
          soc_rhs.tail(m) = -c_soc;
          const Eigen::VectorXd soc = kkt.solve(soc_rhs, 0.0);
          if (!soc.allFinite()) break;
          const Eigen::VectorXd soc_dx = soc.head(n);
          const double alpha_soc = max_step(nlp, b, x, soc_dx, tau);
          Eigen::VectorXd c_soc_trial;
          const auto [theta_s, phi_s] = trial_values(x + alpha_soc * soc_dx, c_soc_trial);
          theta_soc = theta_s;
          if (acceptable(alpha_first, theta_s, phi_s)) {
            accepted = true;
            corrected = true;
            step = soc_dx;
            alpha = alpha_soc;
          } else {
            c_soc = alpha_soc * c_soc + c_soc_trial;
          }
        }
      }
      if (!accepted) alpha *= 0.5;
    }

    if (accepted) {
      if (!f_type) filter.add((1.0 - kGammaTheta) * theta, phi - kGammaPhi * theta);
      x += alpha * step;
      // lambda follows the primal step, z its own step (IPOPT's alpha_k and alpha_k^z).
      lambda += alpha * (lambda_new - lambda);
      z_l += alpha_z * dz_l;
      z_u += alpha_z * dz_u;
      report.last_step_norm = (alpha * step).lpNorm<Eigen::Infinity>();
    } else {
      // Restoration: the current point goes into the filter first, so that the
      // restored point is acceptable against it too.
      filter.add((1.0 - kGammaTheta) * theta, phi - kGammaPhi * theta);
      const Eigen::VectorXd x_before = x;
      if (!restore(nlp, b, x, mu, filter, theta_max, restoration_iterations, options.verbose)) {
        x = x_before;
        report.restoration_failed = true;
        if (options.verbose) std::fprintf(stderr, "ip: restoration failed\n");
        break;
      }
      report.last_step_norm = (x - x_before).lpNorm<Eigen::Infinity>();
      centre_bound_multipliers();
      reset_multipliers = m > 0;
    }
    if (options.verbose) {
      std::fprintf(stderr,
                   "ip %3d  f %.8e  dual %.2e  primal %.2e  compl %.2e  mu %.1e  theta %.2e  "
                   "alpha %.2e of %.2e %s  alpha_z %.2e  delta_w %.1e\n",
                   iteration, e.cost, report.dual_infeasibility, report.primal_infeasibility,
                   report.complementarity, mu, theta, accepted ? alpha : 0.0, alpha_first,
                   corrected ? "soc" : (f_type ? "f" : (accepted ? "h" : "restoration")), alpha_z,
                   kkt.delta_w());
    }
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
  report.restoration_iterations = restoration_iterations;
  if (lambda_out != nullptr) *lambda_out = lambda;
  return report;
}

}  // namespace flyshift::optimal
