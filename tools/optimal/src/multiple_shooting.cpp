#include "flyshift/optimal/multiple_shooting.hpp"

#include <algorithm>
#include <utility>

namespace flyshift::optimal {

namespace {

// g(x_node) - s = 0 for a node's path or terminal constraint, the bounds on g held by its slack
// variables s (at `slack`): nonlinear in the node's state only.
Block slack_constraint_block(int state, int nx, int slack, const BoxedFunction& constraint) {
  const int count = constraint.count;
  Block block;
  for (int i = 0; i < nx; ++i)
    block.variables.push_back(state + i);
  for (int i = 0; i < count; ++i)
    block.variables.push_back(slack + i);
  block.nonlinear_count = nx;
  block.constraint_count = count;
  const NodeFunction g = constraint.function;
  block.evaluate = [g, nx, count](const Eigen::VectorXd& z, Eigen::VectorXd& c) {
    Eigen::VectorXd value(count);
    g(z.head(nx), value);
    c = value - z.tail(count);
    return 0.0;
  };
  return block;
}

}  // namespace

MultipleShooting::MultipleShooting(ShootingProblem problem) : problem_(std::move(problem)) {
  const int nx = problem_.state_count;
  const int nu = problem_.control_count;
  int intervals = 0;
  for (std::size_t p = 0; p < problem_.phases.size(); ++p) {
    for (int k = 0; k < problem_.phases[p].intervals; ++k) {
      interval_phase_.push_back(static_cast<int>(p));
    }
    intervals += problem_.phases[p].intervals;
  }
  node_count_ = intervals + 1;
  control_offset_ = node_count_ * nx;
  duration_offset_ = control_offset_ + intervals * nu;
  int n = duration_offset_ + static_cast<int>(problem_.phases.size());
  path_slack_offset_.assign(static_cast<std::size_t>(node_count_), -1);
  for (int node = 1; node < node_count_; ++node) {
    const Phase& phase =
        problem_
            .phases[static_cast<std::size_t>(interval_phase_[static_cast<std::size_t>(node - 1)])];
    if (phase.path.count > 0) {
      path_slack_offset_[static_cast<std::size_t>(node)] = n;
      n += phase.path.count;
    }
  }
  if (problem_.terminal.count > 0) {
    terminal_slack_offset_ = n;
    n += problem_.terminal.count;
  }

  nlp_.lower = Eigen::VectorXd::Constant(n, -kInfinity);
  nlp_.upper = Eigen::VectorXd::Constant(n, kInfinity);
  nlp_.lower.head(nx) = problem_.initial_state;
  nlp_.upper.head(nx) = problem_.initial_state;
  for (int node = 1; node < node_count_; ++node) {
    const Phase& phase =
        problem_
            .phases[static_cast<std::size_t>(interval_phase_[static_cast<std::size_t>(node - 1)])];
    nlp_.lower.segment(state_index(node), nx) = phase.state_lower;
    nlp_.upper.segment(state_index(node), nx) = phase.state_upper;
    const int slack = path_slack_offset_[static_cast<std::size_t>(node)];
    if (slack >= 0) {
      nlp_.lower.segment(slack, phase.path.count) = phase.path.lower;
      nlp_.upper.segment(slack, phase.path.count) = phase.path.upper;
    }
  }
  for (int k = 0; k < intervals; ++k) {
    const Phase& phase =
        problem_.phases[static_cast<std::size_t>(interval_phase_[static_cast<std::size_t>(k)])];
    nlp_.lower.segment(control_index(k), nu) = phase.control_lower;
    nlp_.upper.segment(control_index(k), nu) = phase.control_upper;
  }
  for (std::size_t p = 0; p < problem_.phases.size(); ++p) {
    nlp_.lower(duration_offset_ + static_cast<int>(p)) = problem_.phases[p].duration_min_s;
    nlp_.upper(duration_offset_ + static_cast<int>(p)) = problem_.phases[p].duration_max_s;
  }
  if (terminal_slack_offset_ >= 0) {
    nlp_.lower.segment(terminal_slack_offset_, problem_.terminal.count) = problem_.terminal.lower;
    nlp_.upper.segment(terminal_slack_offset_, problem_.terminal.count) = problem_.terminal.upper;
  }

  // Interval blocks: [x_k, u_k, T_p | x_{k+1}], nonlinear in the first nx + nu + 1.
  for (int k = 0; k < intervals; ++k) {
    const int p = interval_phase_[static_cast<std::size_t>(k)];
    Block block;
    for (int i = 0; i < nx; ++i)
      block.variables.push_back(state_index(k) + i);
    for (int i = 0; i < nu; ++i)
      block.variables.push_back(control_index(k) + i);
    block.variables.push_back(duration_offset_ + p);
    for (int i = 0; i < nx; ++i)
      block.variables.push_back(state_index(k + 1) + i);
    block.nonlinear_count = nx + nu + 1;
    block.constraint_count = nx;
    block.evaluate = [this, p, nx, nu](const Eigen::VectorXd& z, Eigen::VectorXd& c) {
      Eigen::VectorXd x1(nx);
      const double cost = integrate(p, z.head(nx), z.segment(nx, nu), z(nx + nu), x1);
      c = z.tail(nx) - x1;
      return cost;
    };
    nlp_.blocks.push_back(std::move(block));
  }
  // Path blocks: g(x_k) - s_k = 0, s_k within the path bounds.
  for (int node = 1; node < node_count_; ++node) {
    const int slack = path_slack_offset_[static_cast<std::size_t>(node)];
    if (slack < 0) continue;
    const Phase& phase =
        problem_
            .phases[static_cast<std::size_t>(interval_phase_[static_cast<std::size_t>(node - 1)])];
    nlp_.blocks.push_back(slack_constraint_block(state_index(node), nx, slack, phase.path));
  }
  if (terminal_slack_offset_ >= 0) {
    nlp_.blocks.push_back(slack_constraint_block(state_index(node_count_ - 1), nx,
                                                 terminal_slack_offset_, problem_.terminal));
  }
  // The time cost, linear in the durations.
  Block time;
  for (std::size_t p = 0; p < problem_.phases.size(); ++p) {
    time.variables.push_back(duration_offset_ + static_cast<int>(p));
  }
  const double weight = problem_.time_weight;
  time.evaluate = [weight](const Eigen::VectorXd& z, Eigen::VectorXd&) { return weight * z.sum(); };
  nlp_.blocks.push_back(std::move(time));
}

double MultipleShooting::integrate(int phase, const Eigen::VectorXd& x0, const Eigen::VectorXd& u,
                                   double duration_s, Eigen::VectorXd& x1) const {
  const Phase& ph = problem_.phases[static_cast<std::size_t>(phase)];
  const int steps = problem_.rk4_substeps;
  const double h = duration_s / (ph.intervals * steps);
  const int nx = problem_.state_count;
  Eigen::VectorXd k1(nx);
  Eigen::VectorXd k2(nx);
  Eigen::VectorXd k3(nx);
  Eigen::VectorXd k4(nx);
  x1 = x0;
  double cost = 0.0;
  for (int s = 0; s < steps; ++s) {
    const double l1 = ph.dynamics(x1, u, k1);
    const double l2 = ph.dynamics(x1 + 0.5 * h * k1, u, k2);
    const double l3 = ph.dynamics(x1 + 0.5 * h * k2, u, k3);
    const double l4 = ph.dynamics(x1 + h * k3, u, k4);
    x1 += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    cost += h / 6.0 * (l1 + 2.0 * l2 + 2.0 * l3 + l4);
  }
  return cost;
}

Eigen::VectorXd MultipleShooting::pack(const Trajectory& trajectory) const {
  const int nx = problem_.state_count;
  const int nu = problem_.control_count;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(nlp_.variable_count());
  for (int node = 0; node < node_count_; ++node) {
    z.segment(state_index(node), nx) = trajectory.x[static_cast<std::size_t>(node)];
  }
  for (int k = 0; k + 1 < node_count_; ++k) {
    z.segment(control_index(k), nu) = trajectory.u[static_cast<std::size_t>(k)];
  }
  for (std::size_t p = 0; p < problem_.phases.size(); ++p) {
    z(duration_offset_ + static_cast<int>(p)) = trajectory.phase_duration_s[p];
  }
  for (int node = 1; node < node_count_; ++node) {
    const int slack = path_slack_offset_[static_cast<std::size_t>(node)];
    if (slack < 0) continue;
    const Phase& phase =
        problem_
            .phases[static_cast<std::size_t>(interval_phase_[static_cast<std::size_t>(node - 1)])];
    Eigen::VectorXd g(phase.path.count);
    phase.path.function(trajectory.x[static_cast<std::size_t>(node)], g);
    z.segment(slack, phase.path.count) = g;
  }
  if (terminal_slack_offset_ >= 0) {
    Eigen::VectorXd g(problem_.terminal.count);
    problem_.terminal.function(trajectory.x.back(), g);
    z.segment(terminal_slack_offset_, problem_.terminal.count) = g;
  }
  return z;
}

Trajectory MultipleShooting::unpack(const Eigen::VectorXd& decision) const {
  const Eigen::VectorXd& z = decision;
  const int nx = problem_.state_count;
  const int nu = problem_.control_count;
  Trajectory t;
  for (std::size_t p = 0; p < problem_.phases.size(); ++p) {
    t.phase_duration_s.push_back(z(duration_offset_ + static_cast<int>(p)));
  }
  double time_s = 0.0;
  for (int node = 0; node < node_count_; ++node) {
    t.t_s.push_back(time_s);
    t.x.emplace_back(z.segment(state_index(node), nx));
    const int k = std::min(node, node_count_ - 2);
    t.u.emplace_back(z.segment(control_index(k), nu));
    const int p = interval_phase_[static_cast<std::size_t>(k)];
    t.phase.push_back(p);
    time_s += t.phase_duration_s[static_cast<std::size_t>(p)] /
              problem_.phases[static_cast<std::size_t>(p)].intervals;
  }
  return t;
}

}  // namespace flyshift::optimal
