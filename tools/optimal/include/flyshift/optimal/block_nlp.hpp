// A block-separable nonlinear program, the form a direct transcription produces:
//
//   min_x  sum_b cost_b(x[I_b])   s.t.  c_b(x[I_b]) = 0 for every block b,  lower <= x <= upper
//
// Each block sees only the few variables I_b it depends on (one shooting interval: its two
// nodes, its control and its phase duration), so its Jacobian and Hessian are small dense
// matrices and the program's are sparse. Derivatives are taken by central finite
// differences on the block (the blocks are a few RK4 steps of the plant equations: writing
// their derivatives by hand would re-derive the model, which this tool must not do).
//
// Host code: heap and std::function are fine here (tools/, never firmware/).
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <functional>
#include <limits>
#include <vector>

namespace flyshift::optimal {

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct Block {
  std::vector<int> variables;  // indices into x, in the order `evaluate` sees them
  // How many of the leading `variables` the block is nonlinear in; the rest enter linearly
  // (a shooting defect is linear in its end node), so the Hessian skips them.
  int nonlinear_count = 0;
  int constraint_count = 0;
  // Returns the block's cost at z = x[variables] and writes its constraint values to c
  // (size constraint_count).
  std::function<double(const Eigen::VectorXd& z, Eigen::VectorXd& c)> evaluate;
};

struct BlockNlp {
  Eigen::VectorXd lower;  // lower == upper fixes a variable
  Eigen::VectorXd upper;
  std::vector<Block> blocks;

  [[nodiscard]] int variable_count() const { return static_cast<int>(lower.size()); }
  [[nodiscard]] int constraint_count() const;
};

// Values and first derivatives at a point.
struct NlpEvaluation {
  double cost = 0.0;
  Eigen::VectorXd gradient;              // of the cost
  Eigen::VectorXd constraints;           // c(x), rows in block order
  Eigen::SparseMatrix<double> jacobian;  // dc/dx
};

[[nodiscard]] double evaluate_cost(const BlockNlp& nlp, const Eigen::VectorXd& x,
                                   Eigen::VectorXd* constraints);
[[nodiscard]] NlpEvaluation evaluate_with_derivatives(const BlockNlp& nlp,
                                                      const Eigen::VectorXd& x);
// Hessian of the Lagrangian cost + lambda^T c, assembled from the blocks' finite-difference
// Hessians (lower triangle and diagonal only: the solver's LDL^T reads that half).
[[nodiscard]] Eigen::SparseMatrix<double> lagrangian_hessian(const BlockNlp& nlp,
                                                             const Eigen::VectorXd& x,
                                                             const Eigen::VectorXd& lambda);

}  // namespace flyshift::optimal
