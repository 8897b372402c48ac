// Direct multiple shooting of a multi-phase optimal-control problem into a BlockNlp.
//
// The horizon is a sequence of phases (a shift: clutch open while the ratio changes, then
// the clutch slipping in the new gear), each with its own dynamics x' = f(x, u), running
// cost l(x, u), free or fixed duration T_p, and N_p intervals of length T_p / N_p. The
// controls are constant over an interval; the states are decision variables at every node,
// and each interval contributes the defect x_{k+1} - Phi(x_k, u_k, T_p) = 0, with Phi a few
// classic RK4 steps, and the running cost integrated by the same RK4 as a quadrature state.
// Path constraints g(x) in [lo, hi] hold at the nodes (via bounded slack variables),
// terminal ones at the last node; the first node is fixed at the initial state; the cost
// adds time_weight * sum T_p.
//
// The problem's functions work in scaled units chosen by the caller (O(1) variables; the
// solver's finite differences and tolerances assume it).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "flyshift/optimal/block_nlp.hpp"

namespace flyshift::optimal {

// x' = f(x, u) into x_dot; returns the running cost integrand l(x, u).
using Dynamics = std::function<double(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                      Eigen::VectorXd& x_dot)>;
// g(x) into g.
using NodeFunction = std::function<void(const Eigen::VectorXd& x, Eigen::VectorXd& g)>;

struct BoxedFunction {
  int count = 0;
  NodeFunction function;
  Eigen::VectorXd lower;
  Eigen::VectorXd upper;
};

struct Phase {
  int intervals = 10;
  double duration_min_s = 0.0;  // min == max: a fixed duration
  double duration_max_s = 1.0;
  Dynamics dynamics;
  Eigen::VectorXd control_lower, control_upper;
  Eigen::VectorXd state_lower, state_upper;  // on this phase's nodes after its first
  BoxedFunction path;                        // at the same nodes
};

struct ShootingProblem {
  int state_count = 0;
  int control_count = 0;
  Eigen::VectorXd initial_state;
  std::vector<Phase> phases;
  BoxedFunction terminal;
  double time_weight = 0.0;
  int rk4_substeps = 2;
};

// A trajectory on the shooting grid: nodes t_k, states x_k, and the control held over
// [t_k, t_{k+1}) (the last node repeats the last interval's control).
struct Trajectory {
  std::vector<double> t_s;
  std::vector<Eigen::VectorXd> x;
  std::vector<Eigen::VectorXd> u;
  std::vector<int> phase;  // phase of the interval starting at the node
  std::vector<double> phase_duration_s;
};

class MultipleShooting {
 public:
  explicit MultipleShooting(ShootingProblem problem);

  [[nodiscard]] const BlockNlp& nlp() const { return nlp_; }
  [[nodiscard]] const ShootingProblem& problem() const { return problem_; }
  // Decision vector from a trajectory on this grid (an initial guess); slacks are filled
  // from their functions.
  [[nodiscard]] Eigen::VectorXd pack(const Trajectory& trajectory) const;
  [[nodiscard]] Trajectory unpack(const Eigen::VectorXd& decision) const;
  // Running cost of a decision vector (without the time term).
  [[nodiscard]] int node_count() const { return node_count_; }
  // One interval integrated: end state and running cost.
  [[nodiscard]] double integrate(int phase, const Eigen::VectorXd& x0, const Eigen::VectorXd& u,
                                 double duration_s, Eigen::VectorXd& x1) const;

 private:
  [[nodiscard]] int state_index(int node) const { return node * problem_.state_count; }
  [[nodiscard]] int control_index(int interval) const {
    return control_offset_ + interval * problem_.control_count;
  }

  ShootingProblem problem_;
  BlockNlp nlp_;
  int node_count_ = 0;
  int control_offset_ = 0;
  int duration_offset_ = 0;
  std::vector<int> interval_phase_;
  std::vector<int> path_slack_offset_;  // per node (-1: none)
  int terminal_slack_offset_ = -1;
};

}  // namespace flyshift::optimal
