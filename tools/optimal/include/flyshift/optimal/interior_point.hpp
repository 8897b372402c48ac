// A primal-dual interior-point method for a BlockNlp (written here on Eigen; no solver
// library). It is the scheme of Wächter & Biegler's IPOPT, reduced to what a shooting
// transcription needs:
//
//   - bounds by a log barrier with multipliers z_L, z_U; equality constraints by Newton on
//     the KKT conditions of the barrier problem, solved as one sparse symmetric-indefinite
//     system [W + Sigma + delta_w I, A^T; A, -delta_c I] (Eigen's SimplicialLDLT, AMD
//     ordering);
//   - W is the exact Lagrangian Hessian (finite differences of the blocks, block_nlp.hpp),
//     with IPOPT's inertia correction: delta_w grows until LDL^T shows n positive and m
//     negative pivots, so the step is a descent direction for the merit function;
//   - IPOPT's filter line search (Wächter & Biegler 2006, Algorithm A) on the pair
//     (theta = |c|_1, phi = f - mu sum log(bound distances)) instead of a penalty merit
//     function (whose penalty, once raised by a multiplier spike, never came down and
//     forced tiny steps): switching condition and Armijo on phi for f-type steps, filter
//     margins otherwise, up to four second-order corrections of a rejected full step, the
//     fraction-to-the-boundary rule for the primal variables and the bound multipliers;
//   - below the minimal step, a restoration phase (Gauss-Newton on |c|_2^2 with the
//     barrier and a proximal term, until the filter accepts the point), then least-squares
//     constraint multipliers and centred bound multipliers; if it stalls the problem is
//     locally infeasible and the report says so (restoration_failed);
//   - the barrier parameter decreased monotonically (Fiacco-McCormick) once the barrier
//     problem is solved to kappa * mu.
//
// Convergence is judged on the unscaled-barrier (mu = 0) optimality error, all three parts:
// dual infeasibility |grad f + A^T lambda - z_L + z_U|_inf (scaled as IPOPT does by the
// multipliers' size), primal infeasibility |c|_inf, and complementarity
// |(x - l) z_L|_inf, |(u - x) z_U|_inf. The report gives them and the last step's norm.
#pragma once

#include <Eigen/Core>

#include "flyshift/optimal/block_nlp.hpp"

namespace flyshift::optimal {

struct InteriorPointOptions {
  int max_iterations = 300;
  double tolerance = 1e-6;   // on each part of the optimality error
  double mu_initial = 0.1;   // barrier parameter at the start
  double bound_push = 1e-2;  // initial point moved this far inside its bounds
  // One line per iteration on stderr: the optimality error's parts, mu, theta = |c|_1, the
  // step alpha taken of the largest alpha_max and its kind (f: Armijo on the barrier
  // objective; h: filter margin; soc: second-order correction; restoration), alpha_z and
  // the inertia correction delta_w; restoration steps as "r k  theta phi alpha".
  bool verbose = false;
};

struct InteriorPointReport {
  bool converged = false;
  int iterations = 0;
  double cost = 0.0;
  double dual_infeasibility = 0.0;
  double primal_infeasibility = 0.0;
  double complementarity = 0.0;
  double last_step_norm = 0.0;  // |alpha dx|_inf of the last iteration
  double mu = 0.0;
  int restoration_iterations = 0;   // Gauss-Newton steps of the restoration phase, in all
  bool restoration_failed = false;  // stopped: the violation could not be reduced
};

// Solves from x (the initial guess) and leaves the last iterate in x; lambda (optional)
// receives the constraint multipliers.
[[nodiscard]] InteriorPointReport solve_interior_point(const BlockNlp& nlp, Eigen::VectorXd& x,
                                                       const InteriorPointOptions& options,
                                                       Eigen::VectorXd* lambda = nullptr);

}  // namespace flyshift::optimal
