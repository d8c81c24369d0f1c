// cfk-qp-problems: random QPs of the cfk planner's shape, solved by the firmware's dual
// active-set solver (firmware/qp/), one JSON object per line, for check_qp_cvxopt.py to solve
// again with cvxopt and to check our answers' KKT conditions.
//
//   cfk-qp-problems COUNT SEED > problems.jsonl
//
// The kinds cycle with the index:
//   0 planner, feasible: 7 variables, H = J^T W J + damping, a box, up to kMaxRows ORCA-like rows
//     (a unit normal through a random sphere Jacobian / dt) that a known point satisfies
//   1 planner with the slack: 8 variables, every row relaxed by the slack (s >= 0, weight rho):
//     always feasible, whatever the rows ask
//   2 infeasible: the box and rows that contradict each other or the box
//   3 degenerate: duplicated and scaled rows, more rows through one vertex than variables, a
//     joint pinned (lower = upper), zero rows that are always true
//   4 general: dense H with a condition number up to 1e6, random rows (feasible or not)

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <Eigen/QR>
#include <nlohmann/json.hpp>

#include "math/random.hpp"
#include "qp/dual_qp.hpp"

namespace {

using namespace cfk;
using qp::kVariables;

double unit(Random& rng) { return rng.uniform(-1.0, 1.0); }

qp::Vector random_vector(Random& rng, int n, double scale) {
  qp::Vector v = qp::Vector::Zero();
  for (int i = 0; i < n; ++i) v(i) = scale * unit(rng);
  return v;
}

/// A row like the planner's: n^T J_m / dt for a unit n and a point Jacobian that only the joints
/// up to its body move.
qp::Vector orca_row(Random& rng) {
  Eigen::Vector3d n(unit(rng), unit(rng), unit(rng));
  if (n.norm() < 1e-3) n = Eigen::Vector3d::UnitX();
  n.normalize();
  const int body = static_cast<int>(rng.uniform() * kNumJoints);
  qp::Vector row = qp::Vector::Zero();
  for (int j = 0; j <= body; ++j) {
    const Eigen::Vector3d column(unit(rng), unit(rng), unit(rng));
    row(j) = 0.8 * n.dot(column) / 0.01;
  }
  return row;
}

void planner_objective(Random& rng, qp::Problem& p) {
  Eigen::Matrix<double, 6, kNumJoints> J;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < kNumJoints; ++j) J(i, j) = unit(rng);
  }
  const double w_o = rng.uniform(0.05, 1.0), w_a = std::pow(10.0, rng.uniform(-4.0, -1.0)),
               w_d = std::pow(10.0, rng.uniform(-6.0, -2.0));
  Eigen::Matrix<double, 6, 1> w, xi;
  w << 1, 1, 1, w_o, w_o, w_o;
  for (int i = 0; i < 6; ++i) xi(i) = 0.01 * unit(rng);
  const qp::Vector dq_prev = random_vector(rng, kNumJoints, 0.02);
  p.H.setIdentity();
  p.H.topLeftCorner<kNumJoints, kNumJoints>() =
      J.transpose() * w.asDiagonal() * J + (w_a + w_d) * Eigen::Matrix<double, kNumJoints, kNumJoints>::Identity();
  p.g.setZero();
  p.g.head<kNumJoints>() = -(J.transpose() * w.asDiagonal() * xi) - w_a * dq_prev.head<kNumJoints>();
  for (int j = 0; j < kNumJoints; ++j) {
    p.lower(j) = -rng.uniform(0.0, 0.03);
    p.upper(j) = rng.uniform(0.0, 0.03);
  }
}

qp::Problem make(Random& rng, int kind) {
  qp::Problem p;
  switch (kind) {
    case 0: {
      planner_objective(rng, p);
      qp::Vector feasible = qp::Vector::Zero();
      for (int j = 0; j < kNumJoints; ++j) feasible(j) = rng.uniform(p.lower(j), p.upper(j));
      p.rows = static_cast<int>(rng.uniform() * (qp::kMaxRows + 1));
      for (int i = 0; i < p.rows; ++i) {
        p.a[static_cast<unsigned>(i)] = orca_row(rng);
        p.b[static_cast<unsigned>(i)] = p.a[static_cast<unsigned>(i)].dot(feasible) - rng.uniform(0.0, 0.3);
      }
      break;
    }
    case 1: {
      planner_objective(rng, p);
      const int s = kNumJoints;
      p.H(s, s) = std::pow(10.0, rng.uniform(2.0, 6.0));
      p.g(s) = rng.uniform(0.0, 1.0);
      p.lower(s) = 0.0;
      p.rows = static_cast<int>(rng.uniform() * (qp::kMaxRows + 1));
      for (int i = 0; i < p.rows; ++i) {
        qp::Vector row = orca_row(rng);
        row(s) = 1.0;
        p.a[static_cast<unsigned>(i)] = row;
        p.b[static_cast<unsigned>(i)] = rng.uniform(-0.5, 1.5);
      }
      break;
    }
    case 2: {
      planner_objective(rng, p);
      p.rows = 2 + static_cast<int>(rng.uniform() * (qp::kMaxRows - 1));
      for (int i = 0; i < p.rows; ++i) {
        p.a[static_cast<unsigned>(i)] = orca_row(rng);
        p.b[static_cast<unsigned>(i)] = rng.uniform(-0.3, 0.3);
      }
      // A pair that cannot both hold, or a row beyond what the box allows.
      const int i = static_cast<int>(rng.uniform() * (p.rows - 1));
      if (rng.uniform() < 0.5) {
        p.a[static_cast<unsigned>(i + 1)] = -p.a[static_cast<unsigned>(i)];
        p.b[static_cast<unsigned>(i + 1)] = -p.b[static_cast<unsigned>(i)] + rng.uniform(0.01, 1.0);
      } else {
        const qp::Vector& a = p.a[static_cast<unsigned>(i)];
        double best = 0.0;
        for (int j = 0; j < kNumJoints; ++j) best += a(j) > 0.0 ? a(j) * p.upper(j) : a(j) * p.lower(j);
        p.b[static_cast<unsigned>(i)] = best + rng.uniform(0.01, 1.0);
      }
      break;
    }
    case 3: {
      planner_objective(rng, p);
      const int pinned = static_cast<int>(rng.uniform() * kNumJoints);
      p.lower(pinned) = p.upper(pinned) = 0.5 * (p.lower(pinned) + p.upper(pinned));
      // A vertex inside the box that many rows pass through, with the objective pulling past it.
      qp::Vector vertex = qp::Vector::Zero();
      for (int j = 0; j < kNumJoints; ++j) vertex(j) = j == pinned ? p.lower(j) : 0.5 * (p.lower(j) + p.upper(j));
      const int through = kVariables + static_cast<int>(rng.uniform() * 8);
      p.rows = 0;
      for (int i = 0; i < through && p.rows < qp::kMaxRows; ++i) {
        p.a[static_cast<unsigned>(p.rows)] = orca_row(rng);
        p.b[static_cast<unsigned>(p.rows)] = p.a[static_cast<unsigned>(p.rows)].dot(vertex);
        ++p.rows;
      }
      for (int copies = 0; copies < 6 && p.rows + 2 <= qp::kMaxRows; ++copies) {
        const int src = static_cast<int>(rng.uniform() * p.rows);
        const double scale = copies % 2 ? 1.0 : rng.uniform(0.1, 10.0);
        p.a[static_cast<unsigned>(p.rows)] = scale * p.a[static_cast<unsigned>(src)];
        p.b[static_cast<unsigned>(p.rows)] = scale * p.b[static_cast<unsigned>(src)];
        ++p.rows;
        p.a[static_cast<unsigned>(p.rows)].setZero();  // 0 >= b: always true
        p.b[static_cast<unsigned>(p.rows)] = -rng.uniform(0.0, 1.0);
        ++p.rows;
      }
      p.g.head<kNumJoints>() += random_vector(rng, kNumJoints, 0.5).head<kNumJoints>();
      break;
    }
    default: {
      Eigen::Matrix<double, kNumJoints, kNumJoints> M;
      for (int i = 0; i < kNumJoints; ++i) {
        for (int j = 0; j < kNumJoints; ++j) M(i, j) = unit(rng);
      }
      // Q diag(sigma) Q^T with sigma spread over up to six decades.
      const Eigen::HouseholderQR<Eigen::Matrix<double, kNumJoints, kNumJoints>> qr(M);
      const Eigen::Matrix<double, kNumJoints, kNumJoints> Q = qr.householderQ();
      Eigen::Matrix<double, kNumJoints, 1> sigma;
      const double decades = rng.uniform(0.0, 6.0);
      for (int i = 0; i < kNumJoints; ++i) sigma(i) = std::pow(10.0, -decades * rng.uniform());
      p.H.setIdentity();
      p.H.topLeftCorner<kNumJoints, kNumJoints>() = Q * sigma.asDiagonal() * Q.transpose();
      p.g = random_vector(rng, kNumJoints, 1.0);
      for (int j = 0; j < kNumJoints; ++j) {
        if (rng.uniform() < 0.7) p.lower(j) = -rng.uniform(0.0, 2.0);
        if (rng.uniform() < 0.7) p.upper(j) = rng.uniform(0.0, 2.0);
      }
      p.rows = static_cast<int>(rng.uniform() * (qp::kMaxRows + 1));
      for (int i = 0; i < p.rows; ++i) {
        p.a[static_cast<unsigned>(i)] = random_vector(rng, kNumJoints, 1.0);
        p.b[static_cast<unsigned>(i)] = rng.uniform(-1.5, 0.5);
      }
      break;
    }
  }
  return p;
}

nlohmann::json to_json(const qp::Vector& v) {
  nlohmann::json j = nlohmann::json::array();
  for (int i = 0; i < kVariables; ++i) j.push_back(v(i));
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: cfk-qp-problems COUNT SEED\n");
    return 2;
  }
  const long count = std::atol(argv[1]);
  Random rng(std::strtoull(argv[2], nullptr, 10));
  constexpr const char* kStatus[] = {"optimal", "iteration_cap", "infeasible", "not_convex", "bad_problem"};
  for (long k = 0; k < count; ++k) {
    const int kind = static_cast<int>(k % 5);
    const qp::Problem p = make(rng, kind);
    const qp::Solution s = qp::solve(p);
    nlohmann::json j;
    j["index"] = k;
    j["kind"] = kind;
    nlohmann::json H = nlohmann::json::array();
    for (int i = 0; i < kVariables; ++i) H.push_back(to_json(p.H.row(i).transpose()));
    j["H"] = H;
    j["g"] = to_json(p.g);
    // Bounds as given (+-1e300 for none) and every constraint in the solver's numbering.
    j["lower"] = to_json(p.lower);
    j["upper"] = to_json(p.upper);
    nlohmann::json rows = nlohmann::json::array();
    for (int i = 0; i < p.rows; ++i)
      rows.push_back({{"a", to_json(p.a[static_cast<unsigned>(i)])}, {"b", p.b[static_cast<unsigned>(i)]}});
    j["rows"] = rows;
    j["status"] = kStatus[static_cast<int>(s.status)];
    j["iterations"] = s.iterations;
    j["x"] = to_json(s.x);
    j["objective"] = s.objective;
    nlohmann::json row_multipliers = nlohmann::json::array();
    for (int i = 0; i < p.rows; ++i) row_multipliers.push_back(s.multiplier[static_cast<unsigned>(i)]);
    nlohmann::json lower_multipliers = nlohmann::json::array(), upper_multipliers = nlohmann::json::array();
    for (int i = 0; i < kVariables; ++i) {
      lower_multipliers.push_back(s.multiplier[static_cast<unsigned>(qp::kMaxRows + i)]);
      upper_multipliers.push_back(s.multiplier[static_cast<unsigned>(qp::kMaxRows + kVariables + i)]);
    }
    j["multipliers"] = {{"rows", row_multipliers}, {"lower", lower_multipliers}, {"upper", upper_multipliers}};
    std::printf("%s\n", j.dump().c_str());
  }
  return 0;
}
