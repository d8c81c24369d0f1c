#pragma once

#include <vector>

#include "oracle/sphere_world.hpp"

/// The avoidability oracle's trajectory optimisation: a direct transcription of every arm's
/// joint motion over a window, solved by IPOPT (Debian's coinor-libipopt).
///
///   variables   q_w for w = 0..W (every arm's 7 joints; the window's samples, one control
///               period h apart), and d, the smallest clearance
///   maximise    d  (capped), less a small weight on the joints' squared accelerations
///   subject to  q_0, q_1 fixed (where the run was, and its velocity, when the window opens);
///               position limits (bounds); |q_{w+1} - q_w| <= v_max h; |q_{w+1} - 2 q_w + q_{w-1}|
///               <= a_max h^2; q_W = q_{W-1} (at rest when the window closes: it holds there);
///               |c_i(q_w) - c_j| - d >= r_i + r_j + margin for each listed pair and sample
///               (the obstacles at their known positions at that sample's time).
///
/// The setpoints are what a controller at period h could command within the limits (an ideal
/// plant follows them as the kinematic runner's does). First derivatives are exact (the spheres'
/// position Jacobians); the Hessian is IPOPT's limited-memory approximation.

namespace cfk::sim::oracle {

/// One clearance constraint: pair `pair` (SphereWorld::pairs()) at sample w, the obstacle at time t.
struct Entry {
  int w = 0;
  double t_s = 0.0;
  int pair = 0;
};

struct Window {
  int samples = 0;    ///< W + 1
  double h_s = 0.01;  ///< sample spacing: the control period
  double t0_s = 0.0;  ///< time of sample 0
  double acceleration_radps2 = 8.0;
  double margin_m = 0.005;   ///< added to every pair's radii in the optimisation (verified at 0)
  double cap_m = 0.02;       ///< d is not pushed beyond this
  double smoothness = 1e-3;  ///< weight of the mean squared acceleration (in units of a_max)
  int max_iterations = 300;
};

struct SolveReport {
  bool solved = false;  ///< IPOPT reports a (possibly acceptable) optimum
  int iterations = 0;
  double d_m = 0.0;  ///< the optimised smallest clearance (with the margin)
  int status = 0;    ///< IPOPT's ApplicationReturnStatus
};

/// Solves from `guess` ([w][arm], samples entries; samples 0 and 1 are kept as they are) with
/// the clearance constraints `entries`; the result overwrites `guess`.
SolveReport solve_window(const SphereWorld& world, const Window& window, const std::vector<Entry>& entries,
                         std::vector<std::vector<JointVector>>& guess);

}  // namespace cfk::sim::oracle
