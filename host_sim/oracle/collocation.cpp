#include "oracle/collocation.hpp"

#include <algorithm>
#include <cmath>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include "kinematics/kinematics.hpp"

namespace cfk::sim::oracle {
namespace {

using Ipopt::Index;
using Ipopt::Number;

/// IPOPT's view of one window (see collocation.hpp for the problem).
class WindowNlp : public Ipopt::TNLP {
 public:
  WindowNlp(const SphereWorld& world, const Window& window, const std::vector<Entry>& entries,
            std::vector<std::vector<JointVector>>& guess)
      : world_(world),
        window_(window),
        entries_(entries),
        guess_(guess),
        arms_(world.num_arms()),
        samples_(window.samples),
        states_(static_cast<std::size_t>(window.samples)) {
    for (auto& s : states_) s.resize(static_cast<std::size_t>(arms_));
    const double h = window.h_s;
    accel_step_ = window.acceleration_radps2 * h * h;
    accel_terms_ = (samples_ - 2) * arms_ * kNumJoints;
  }

  [[nodiscard]] const SolveReport& report() const { return report_; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = num_vars();
    const int joints = arms_ * kNumJoints;
    // Velocity rows for w = 1 .. W-2 (the last step is the terminal equality), acceleration rows for
    // w = 1 .. W-1, the terminal rows, the clearance rows.
    velocity_rows_ = (samples_ - 3) * joints;
    accel_rows_ = (samples_ - 2) * joints;
    terminal_rows_ = joints;
    m = velocity_rows_ + accel_rows_ + terminal_rows_ + static_cast<Index>(entries_.size());
    nnz_jac_g = 2 * velocity_rows_ + 3 * accel_rows_ + 2 * terminal_rows_;
    for (const Entry& e : entries_) nnz_jac_g += entry_nonzeros(e);
    // The objective's Hessian (the smoothness term: each joint's second-difference operator D^T D,
    // a band of width 2); the constraints' curvature is left out (a Gauss-Newton-like step).
    nnz_h_lag = 0;
    for (int w = 0; w < samples_; ++w) nnz_h_lag += std::min(w, 2) + 1;
    nnz_h_lag *= stride();
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (int w = 0; w < samples_; ++w) {
      for (int a = 0; a < arms_; ++a) {
        const ArmModel& model = world_.arm_model(a);
        for (int j = 0; j < kNumJoints; ++j) {
          const Index i = var(w, a, j);
          if (w <= 1) {
            x_l[i] = x_u[i] = guess_[static_cast<std::size_t>(w)][static_cast<std::size_t>(a)](j);  // fixed
          } else {
            x_l[i] = model.lower_rad(j);
            x_u[i] = model.upper_rad(j);
          }
        }
      }
    }
    x_l[n - 1] = -1.0;
    x_u[n - 1] = window_.cap_m;
    Index r = 0;
    for (int w = 1; w <= samples_ - 3; ++w) {
      for (int a = 0; a < arms_; ++a) {
        for (int j = 0; j < kNumJoints; ++j, ++r) {
          const double v = world_.arm_model(a).velocity_limit_radps(j) * window_.h_s;
          g_l[r] = -v;
          g_u[r] = v;
        }
      }
    }
    for (int w = 1; w <= samples_ - 2; ++w) {
      for (int k = 0; k < arms_ * kNumJoints; ++k, ++r) {
        g_l[r] = -accel_step_;
        g_u[r] = accel_step_;
      }
    }
    for (int k = 0; k < arms_ * kNumJoints; ++k, ++r) g_l[r] = g_u[r] = 0.0;
    for (const Entry& e : entries_) {
      g_l[r] = world_.radii(world_.pairs()[static_cast<std::size_t>(e.pair)]) + window_.margin_m;
      g_u[r] = 2e19;  // no upper bound
      ++r;
    }
    return r == m;
  }

  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (int w = 0; w < samples_; ++w) {
      for (int a = 0; a < arms_; ++a) {
        for (int j = 0; j < kNumJoints; ++j)
          x[var(w, a, j)] = guess_[static_cast<std::size_t>(w)][static_cast<std::size_t>(a)](j);
      }
    }
    // d starts at what the guess achieves (inside its bounds).
    update(x);
    double d = window_.cap_m - 1e-4;
    for (const Entry& e : entries_) {
      const Pair& p = world_.pairs()[static_cast<std::size_t>(e.pair)];
      d = std::min(d, world_.gap(p, states_[static_cast<std::size_t>(e.w)], e.t_s) - window_.margin_m);
    }
    x[n - 1] = std::max(d, -1.0 + 1e-3);
    return true;
  }

  bool eval_f(Index n, const Number* x, bool new_x, Number& f) override {
    stale_ = stale_ || new_x;  // (IPOPT says new_x only to the first evaluation at a point)
    double s = 0.0;
    for (int w = 1; w <= samples_ - 2; ++w) {
      for (int k = 0; k < arms_ * kNumJoints; ++k) {
        const double acc =
            (x[w * stride() + stride() + k] - 2.0 * x[w * stride() + k] + x[w * stride() - stride() + k]) / accel_step_;
        s += acc * acc;
      }
    }
    f = -x[n - 1] + window_.smoothness * s / accel_terms_;
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool new_x, Number* grad) override {
    stale_ = stale_ || new_x;
    std::fill(grad, grad + n, 0.0);
    const double c = 2.0 * window_.smoothness / accel_terms_ / accel_step_;
    for (int w = 1; w <= samples_ - 2; ++w) {
      for (int k = 0; k < arms_ * kNumJoints; ++k) {
        const Index next = w * stride() + stride() + k, now = w * stride() + k, before = w * stride() - stride() + k;
        const double acc = (x[next] - 2.0 * x[now] + x[before]) / accel_step_;
        grad[next] += c * acc;
        grad[now] -= 2.0 * c * acc;
        grad[before] += c * acc;
      }
    }
    grad[n - 1] = -1.0;
    return true;
  }

  bool eval_g(Index n, const Number* x, bool new_x, Index, Number* g) override {
    if (new_x || stale_) update(x);
    Index r = 0;
    for (int w = 1; w <= samples_ - 3; ++w) {
      for (int k = 0; k < stride(); ++k) g[r++] = x[(w + 1) * stride() + k] - x[w * stride() + k];
    }
    for (int w = 1; w <= samples_ - 2; ++w) {
      for (int k = 0; k < stride(); ++k)
        g[r++] = x[(w + 1) * stride() + k] - 2.0 * x[w * stride() + k] + x[(w - 1) * stride() + k];
    }
    const int last = samples_ - 1;
    for (int k = 0; k < stride(); ++k) g[r++] = x[last * stride() + k] - x[(last - 1) * stride() + k];
    for (const Entry& e : entries_) {
      const Pair& p = world_.pairs()[static_cast<std::size_t>(e.pair)];
      const auto& states = states_[static_cast<std::size_t>(e.w)];
      g[r++] = world_.gap(p, states, e.t_s) + world_.radii(p) - x[n - 1];
    }
    return true;
  }

  bool eval_jac_g(Index n, const Number* x, bool new_x, Index, Index, Index* row, Index* col, Number* values) override {
    stale_ = stale_ || new_x;
    if (values != nullptr && stale_) update(x);
    Index r = 0, k = 0;
    auto put = [&](Index c, double v) {
      if (values == nullptr) {
        row[k] = r;
        col[k] = c;
      } else {
        values[k] = v;
      }
      ++k;
    };
    for (int w = 1; w <= samples_ - 3; ++w) {
      for (int i = 0; i < stride(); ++i, ++r) {
        put(w * stride() + i, -1.0);
        put((w + 1) * stride() + i, 1.0);
      }
    }
    for (int w = 1; w <= samples_ - 2; ++w) {
      for (int i = 0; i < stride(); ++i, ++r) {
        put((w - 1) * stride() + i, 1.0);
        put(w * stride() + i, -2.0);
        put((w + 1) * stride() + i, 1.0);
      }
    }
    const int last = samples_ - 1;
    for (int i = 0; i < stride(); ++i, ++r) {
      put((last - 1) * stride() + i, -1.0);
      put(last * stride() + i, 1.0);
    }
    for (const Entry& e : entries_) {
      const Pair& p = world_.pairs()[static_cast<std::size_t>(e.pair)];
      Eigen::Vector3d normal = Eigen::Vector3d::UnitX();
      std::array<double, kNumJoints> own{}, other{};
      if (values != nullptr) {
        const auto& states = states_[static_cast<std::size_t>(e.w)];
        const Eigen::Vector3d c = states[static_cast<std::size_t>(p.arm)].centers[static_cast<std::size_t>(p.sphere)];
        const Eigen::Vector3d apart = c - world_.other_center(p, states, e.t_s);
        if (apart.norm() > 1e-12) normal = apart.normalized();
        jacobian_row(states[static_cast<std::size_t>(p.arm)], world_.body_of(p.arm, p.sphere), c, normal, own);
        if (p.kind == PairKind::kArm) {
          const Eigen::Vector3d co =
              states[static_cast<std::size_t>(p.other)].centers[static_cast<std::size_t>(p.other_sphere)];
          jacobian_row(states[static_cast<std::size_t>(p.other)], world_.body_of(p.other, p.other_sphere), co, -normal,
                       other);
        }
      }
      for (int j = 0; j < kNumJoints; ++j) put(var(e.w, p.arm, j), own[static_cast<std::size_t>(j)]);
      if (p.kind == PairKind::kArm) {
        for (int j = 0; j < kNumJoints; ++j) put(var(e.w, p.other, j), other[static_cast<std::size_t>(j)]);
      }
      put(n - 1, -1.0);
      ++r;
    }
    return true;
  }

  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index, Index* row, Index* col,
              Number* values) override {
    // Coefficient of (x_w, x_v) in sum over acceleration terms t = 1..W-2 of (x_{t+1} - 2 x_t + x_{t-1})^2.
    auto coefficient = [&](int w, int v) {
      static constexpr double kStencil[3] = {1.0, -2.0, 1.0};
      double c = 0.0;
      for (int t = 1; t <= samples_ - 2; ++t) {
        const int iw = w - t + 1, iv = v - t + 1;
        if (iw >= 0 && iw <= 2 && iv >= 0 && iv <= 2) c += kStencil[iw] * kStencil[iv];
      }
      return c;
    };
    const double scale = 2.0 * window_.smoothness / accel_terms_ / (accel_step_ * accel_step_);
    Index k = 0;
    for (int w = 0; w < samples_; ++w) {
      for (int v = std::max(0, w - 2); v <= w; ++v) {
        const double c = values != nullptr ? obj_factor * scale * coefficient(w, v) : 0.0;
        for (int i = 0; i < stride(); ++i, ++k) {
          if (values == nullptr) {
            row[k] = w * stride() + i;
            col[k] = v * stride() + i;
          } else {
            values[k] = c;
          }
        }
      }
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    for (int w = 2; w < samples_; ++w) {
      for (int a = 0; a < arms_; ++a) {
        for (int j = 0; j < kNumJoints; ++j)
          guess_[static_cast<std::size_t>(w)][static_cast<std::size_t>(a)](j) = x[var(w, a, j)];
      }
    }
    report_.d_m = x[n - 1];
    report_.solved = status == Ipopt::SUCCESS || status == Ipopt::STOP_AT_ACCEPTABLE_POINT;
  }

 private:
  [[nodiscard]] int stride() const { return arms_ * kNumJoints; }
  [[nodiscard]] Index var(int w, int a, int j) const { return (w * arms_ + a) * kNumJoints + j; }
  [[nodiscard]] Index num_vars() const { return samples_ * stride() + 1; }
  /// Jacobian entries of a clearance row: the arm's joints (and the other arm's), and d.
  [[nodiscard]] int entry_nonzeros(const Entry& e) const {
    return world_.pairs()[static_cast<std::size_t>(e.pair)].kind == PairKind::kArm ? 2 * kNumJoints + 1
                                                                                   : kNumJoints + 1;
  }

  /// The row of d|c - o|/dq for a sphere centre c on body `body`: normal . (axis_i x (c - p_i)).
  static void jacobian_row(const ArmState& s, int body, const Eigen::Vector3d& c, const Eigen::Vector3d& normal,
                           std::array<double, kNumJoints>& out) {
    out.fill(0.0);
    for (int i = 0; i <= body; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      out[ui] = s.data.axis[ui].cross(c - s.data.body[ui].p).dot(normal);
    }
  }

  void update(const Number* x) {
    stale_ = false;
    for (int w = 0; w < samples_; ++w) {
      for (int a = 0; a < arms_; ++a) {
        JointVector q;
        for (int j = 0; j < kNumJoints; ++j) q(j) = x[var(w, a, j)];
        world_.arm_state(a, q, states_[static_cast<std::size_t>(w)][static_cast<std::size_t>(a)]);
      }
    }
  }

  const SphereWorld& world_;
  const Window& window_;
  const std::vector<Entry>& entries_;
  std::vector<std::vector<JointVector>>& guess_;
  int arms_, samples_;
  double accel_step_ = 0.0;
  int accel_terms_ = 1;
  Index velocity_rows_ = 0, accel_rows_ = 0, terminal_rows_ = 0;
  std::vector<std::vector<ArmState>> states_;
  bool stale_ = true;  ///< states_ are not of the point IPOPT evaluates now
  SolveReport report_{};
};

}  // namespace

SolveReport solve_window(const SphereWorld& world, const Window& window, const std::vector<Entry>& entries,
                         std::vector<std::vector<JointVector>>& guess) {
  Ipopt::SmartPtr<WindowNlp> nlp = new WindowNlp(world, window, entries, guess);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetIntegerValue("print_level", 0);
  // Exact second derivatives of the objective, none of the clearance rows (a Gauss-Newton-like
  // step): 18 iterations of 30 ms where the limited-memory approximation took 185 of 58 ms.
  app->Options()->SetStringValue("hessian_approximation", "exact");
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  app->Options()->SetNumericValue("tol", 1e-6);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-9);
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  app->Options()->SetIntegerValue("max_iter", window.max_iterations);
  SolveReport report;
  if (app->Initialize() != Ipopt::Solve_Succeeded) return report;
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::GetRawPtr(nlp));
  report = nlp->report();
  report.status = static_cast<int>(status);
  Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
  if (Ipopt::IsValid(stats)) report.iterations = stats->IterationCount();
  return report;
}

}  // namespace cfk::sim::oracle
