#include "flyshift/optimal/block_nlp.hpp"

#include <algorithm>
#include <cmath>

namespace flyshift::optimal {

namespace {
// Central differences: truncation O(h^2), rounding O(eps/h) for first and O(eps/h^2) for
// second derivatives. The transcriptions keep their variables O(1) (scaled units), so these
// absolute-relative steps balance the two at ~1e-10 (Jacobian) and ~1e-8 (Hessian).
constexpr double kJacobianStep = 1e-6;
constexpr double kHessianStep = 1e-4;

double step_for(double value, double relative) {
  return relative * std::max(1.0, std::abs(value));
}

Eigen::VectorXd gather(const Block& block, const Eigen::VectorXd& x) {
  Eigen::VectorXd z(static_cast<Eigen::Index>(block.variables.size()));
  for (std::size_t i = 0; i < block.variables.size(); ++i) {
    z(static_cast<Eigen::Index>(i)) = x(block.variables[i]);
  }
  return z;
}
}  // namespace

int BlockNlp::constraint_count() const {
  int count = 0;
  for (const Block& block : blocks)
    count += block.constraint_count;
  return count;
}

double evaluate_cost(const BlockNlp& nlp, const Eigen::VectorXd& x, Eigen::VectorXd* constraints) {
  double cost = 0.0;
  if (constraints != nullptr) constraints->resize(nlp.constraint_count());
  int row = 0;
  Eigen::VectorXd c;
  for (const Block& block : nlp.blocks) {
    c.resize(block.constraint_count);
    cost += block.evaluate(gather(block, x), c);
    if (constraints != nullptr) constraints->segment(row, block.constraint_count) = c;
    row += block.constraint_count;
  }
  return cost;
}

NlpEvaluation evaluate_with_derivatives(const BlockNlp& nlp, const Eigen::VectorXd& x) {
  NlpEvaluation e;
  e.gradient = Eigen::VectorXd::Zero(nlp.variable_count());
  e.constraints.resize(nlp.constraint_count());
  std::vector<Eigen::Triplet<double>> triplets;
  int row = 0;
  Eigen::VectorXd c;
  Eigen::VectorXd c_plus;
  Eigen::VectorXd c_minus;
  for (const Block& block : nlp.blocks) {
    const int m = block.constraint_count;
    c.resize(m);
    c_plus.resize(m);
    c_minus.resize(m);
    Eigen::VectorXd z = gather(block, x);
    e.cost += block.evaluate(z, c);
    e.constraints.segment(row, m) = c;
    for (Eigen::Index j = 0; j < z.size(); ++j) {
      const double original = z(j);
      const double h = step_for(original, kJacobianStep);
      z(j) = original + h;
      const double f_plus = block.evaluate(z, c_plus);
      z(j) = original - h;
      const double f_minus = block.evaluate(z, c_minus);
      z(j) = original;
      const int column = block.variables[static_cast<std::size_t>(j)];
      e.gradient(column) += (f_plus - f_minus) / (2.0 * h);
      for (int i = 0; i < m; ++i) {
        const double derivative = (c_plus(i) - c_minus(i)) / (2.0 * h);
        if (derivative != 0.0) triplets.emplace_back(row + i, column, derivative);
      }
    }
    row += m;
  }
  e.jacobian.resize(nlp.constraint_count(), nlp.variable_count());
  e.jacobian.setFromTriplets(triplets.begin(), triplets.end());
  return e;
}

Eigen::SparseMatrix<double> lagrangian_hessian(const BlockNlp& nlp, const Eigen::VectorXd& x,
                                               const Eigen::VectorXd& lambda) {
  std::vector<Eigen::Triplet<double>> triplets;
  int row = 0;
  Eigen::VectorXd c;
  for (const Block& block : nlp.blocks) {
    const int m = block.constraint_count;
    const int n = block.nonlinear_count;
    c.resize(m);
    const Eigen::VectorXd multipliers = lambda.segment(row, m);
    row += m;
    if (n == 0) continue;
    Eigen::VectorXd z = gather(block, x);
    auto lagrangian = [&](const Eigen::VectorXd& point) {
      const double cost = block.evaluate(point, c);
      return cost + multipliers.dot(c);
    };
    const double l0 = lagrangian(z);
    Eigen::VectorXd h(n);
    for (int i = 0; i < n; ++i)
      h(i) = step_for(z(i), kHessianStep);
    Eigen::MatrixXd H(n, n);
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd p = z;
      p(i) += h(i);
      const double l_plus = lagrangian(p);
      p(i) = z(i) - h(i);
      const double l_minus = lagrangian(p);
      H(i, i) = (l_plus - 2.0 * l0 + l_minus) / (h(i) * h(i));
      for (int j = i + 1; j < n; ++j) {
        Eigen::VectorXd q = z;
        q(i) += h(i);
        q(j) += h(j);
        const double l_pp = lagrangian(q);
        q(j) = z(j) - h(j);
        const double l_pm = lagrangian(q);
        q(i) = z(i) - h(i);
        const double l_mm = lagrangian(q);
        q(j) = z(j) + h(j);
        const double l_mp = lagrangian(q);
        H(i, j) = H(j, i) = (l_pp - l_pm - l_mp + l_mm) / (4.0 * h(i) * h(j));
      }
    }
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const int r = block.variables[static_cast<std::size_t>(i)];
        const int col = block.variables[static_cast<std::size_t>(j)];
        if (H(i, j) != 0.0 && r >= col) triplets.emplace_back(r, col, H(i, j));
      }
    }
  }
  Eigen::SparseMatrix<double> hessian(nlp.variable_count(), nlp.variable_count());
  hessian.setFromTriplets(triplets.begin(), triplets.end());
  return hessian;
}

}  // namespace flyshift::optimal
