#include "gain_design.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "ftsmc/reference.hpp"

namespace ftsmc::study {

namespace {

struct Motion {  // ideal error motion of one joint at one time
  double e, de, dde;
};

// The ideal sliding motion of one joint from e0, de0 (S1 = 0 for t < tf).
class IdealJoint {
 public:
  IdealJoint(const law::Params& p, double e0, double de0, double h)
      : n_(p.n), T_(p.T_s), tf_(p.tf_s), h_(h) {
    const double sigma0 = tf_ * de0 + n_ * (1.0 - std::exp(-e0));
    D_ = -sigma0;
    A_ = D_ / (T_ * T_);
    B_ = -2.0 * A_ * T_;
    e_ = e0;
    t_ = 0.0;
  }
  double alpha(double t) const { return t > T_ ? 0.0 : A_ * t * t + B_ * t + D_; }
  double alpha_dot(double t) const { return t > T_ ? 0.0 : 2.0 * A_ * t + B_; }
  // e' from S1 = 0.
  double rate(double t, double e) const { return -(n_ * (1.0 - std::exp(-e)) + alpha(t)) / (tf_ - t); }

  // The motion at t (t must not decrease between calls).
  Motion at(double t) {
    if (t >= tf_) return {0.0, 0.0, 0.0};
    if (t > T_) {
      if (!have_b_) {
        advance_to(T_);
        b_ = (std::exp(e_) - 1.0) / std::pow(tf_ - T_, n_);
        have_b_ = true;
      }
      // e = ln w, w = 1 + b tau^n, tau = tf - t (9), (10).
      const double tau = tf_ - t;
      const double w = 1.0 + b_ * std::pow(tau, n_);
      const double w1 = -b_ * n_ * std::pow(tau, n_ - 1.0);
      const double w2 = b_ * n_ * (n_ - 1.0) * std::pow(tau, n_ - 2.0);
      return {std::log(w), w1 / w, w2 / w - (w1 / w) * (w1 / w)};
    }
    advance_to(t);
    const double de = rate(t, e_);
    // d/dt of (tf - t) e' + n (1 - e^{-e}) + alpha = 0.
    const double dde = (de - n_ * std::exp(-e_) * de - alpha_dot(t)) / (tf_ - t);
    return {e_, de, dde};
  }

 private:
  void advance_to(double t) {  // RK4 on [t_, t] in steps of at most h
    while (t_ < t) {
      const double h = std::min(h_, t - t_);
      const double k1 = rate(t_, e_);
      const double k2 = rate(t_ + h / 2, e_ + h / 2 * k1);
      const double k3 = rate(t_ + h / 2, e_ + h / 2 * k2);
      const double k4 = rate(t_ + h, e_ + h * k3);
      e_ += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      t_ += h;
    }
  }
  double n_, T_, tf_, h_;
  double A_ = 0, B_ = 0, D_ = 0, e_ = 0, t_ = 0, b_ = 0;
  bool have_b_ = false;
};

plant::TwoLinkPlant::Params masses(const law::Params& p, double m1, double m2) {
  plant::TwoLinkPlant::Params r = plant::TwoLinkPlant::Params::from(p.nominal, false);
  r.m1_kg = m1;
  r.m2_kg = m2;
  return r;
}

struct Eval {
  double minv_d[2];  // worst over u_d of |(M0^-1 d)_i|
  double u[2];       // worst over u_d of |u_i| the true plant needs
};

Eval evaluate(const plant::TwoLinkPlant& nominal, const plant::TwoLinkPlant& truth, const double (&U)[2],
              const plant::Vec2d& q, const plant::Vec2d& dq, const plant::Vec2d& qdd) {
  const auto t0 = nominal.terms(q, dq);
  const auto t1 = truth.terms(q, dq);
  // a = (M0 - M) qdd + (C0 - C) dq + (G0 - G); d = a + u_d.
  const double a0 = (t0.M11 - t1.M11) * qdd[0] + (t0.M12 - t1.M12) * qdd[1] + t0.Cdq[0] - t1.Cdq[0] +
                    t0.G[0] - t1.G[0];
  const double a1 = (t0.M12 - t1.M12) * qdd[0] + (t0.M22 - t1.M22) * qdd[1] + t0.Cdq[1] - t1.Cdq[1] +
                    t0.G[1] - t1.G[1];
  const double det = t0.M11 * t0.M22 - t0.M12 * t0.M12;
  const double i00 = t0.M22 / det, i01 = -t0.M12 / det, i11 = t0.M11 / det;
  Eval r;
  r.minv_d[0] = std::fabs(i00 * a0 + i01 * a1) + std::fabs(i00) * U[0] + std::fabs(i01) * U[1];
  r.minv_d[1] = std::fabs(i01 * a0 + i11 * a1) + std::fabs(i01) * U[0] + std::fabs(i11) * U[1];
  // u = M qdd + C dq + G - u_d.
  r.u[0] = std::fabs(t1.M11 * qdd[0] + t1.M12 * qdd[1] + t1.Cdq[0] + t1.G[0]) + U[0];
  r.u[1] = std::fabs(t1.M12 * qdd[0] + t1.M22 * qdd[1] + t1.Cdq[1] + t1.G[1]) + U[1];
  return r;
}

}  // namespace

DesignResult design(const DesignInput& in) {
  DesignResult r;
  const plant::TwoLinkPlant nominal(plant::TwoLinkPlant::Params::from(in.law.nominal, false), in.x0);
  std::vector<plant::TwoLinkPlant> vertices, grid;
  std::vector<std::pair<double, double>> vm, gm;
  for (double m1 : {in.m1_kg.lo, in.m1_kg.hi}) {
    for (double m2 : {in.m2_kg.lo, in.m2_kg.hi}) {
      vertices.emplace_back(masses(in.law, m1, m2), in.x0);
      vm.emplace_back(m1, m2);
    }
  }
  if (in.grid > 1) {
    for (int a = 0; a < in.grid; ++a) {
      for (int b = 0; b < in.grid; ++b) {
        const double m1 = in.m1_kg.lo + (in.m1_kg.hi - in.m1_kg.lo) * a / (in.grid - 1);
        const double m2 = in.m2_kg.lo + (in.m2_kg.hi - in.m2_kg.lo) * b / (in.grid - 1);
        grid.emplace_back(masses(in.law, m1, m2), in.x0);
        gm.emplace_back(m1, m2);
      }
    }
  }
  // Initial states: x0, plus the 16 corners of the x0 box if a spread is given.
  std::vector<plant::TwoLinkPlant::State> starts{in.x0};
  if (in.q0_spread_rad > 0.0 || in.dq0_spread_radps > 0.0) {
    for (int c = 0; c < 16; ++c) {
      plant::TwoLinkPlant::State s = in.x0;
      for (int i = 0; i < 2; ++i) {
        s.q_rad[i] += ((c >> i) & 1 ? 1.0 : -1.0) * in.q0_spread_rad;
        s.dq_radps[i] += ((c >> (2 + i)) & 1 ? 1.0 : -1.0) * in.dq0_spread_radps;
      }
      starts.push_back(s);
    }
  }
  const PaperReference ref;
  const double h = std::min(in.step_s, 1e-4);
  const int steps = static_cast<int>(std::llround(in.duration_s / in.step_s));
  for (const auto& x0 : starts) {
    const RefSample r0 = ref.sample(0.0f);
    IdealJoint j0(in.law, x0.q_rad[0] - static_cast<double>(r0.q_rad[0]),
                  x0.dq_radps[0] - static_cast<double>(r0.dq_radps[0]), h);
    IdealJoint j1(in.law, x0.q_rad[1] - static_cast<double>(r0.q_rad[1]),
                  x0.dq_radps[1] - static_cast<double>(r0.dq_radps[1]), h);
    ++r.motions;
    for (int k = 0; k <= steps; ++k) {
      const double t = k * in.step_s;
      const RefSample rs = ref.sample(static_cast<float>(t));
      const Motion a = j0.at(t), b = j1.at(t);
      const plant::Vec2d q{static_cast<double>(rs.q_rad[0]) + a.e, static_cast<double>(rs.q_rad[1]) + b.e};
      const plant::Vec2d dq{static_cast<double>(rs.dq_radps[0]) + a.de,
                            static_cast<double>(rs.dq_radps[1]) + b.de};
      const plant::Vec2d qdd{static_cast<double>(rs.ddq_radps2[0]) + a.dde,
                             static_cast<double>(rs.ddq_radps2[1]) + b.dde};
      for (size_t v = 0; v < vertices.size(); ++v) {
        const Eval ev = evaluate(nominal, vertices[v], in.ud_bound_Nm, q, dq, qdd);
        for (int i = 0; i < 2; ++i) {
          if (ev.minv_d[i] > r.bound[i]) {
            r.bound[i] = ev.minv_d[i];
            if (ev.minv_d[i] >= std::max(r.bound[0], r.bound[1])) {
              r.worst_t_s = t;
              r.worst_m1 = vm[v].first;
              r.worst_m2 = vm[v].second;
              r.worst_joint = i;
            }
          }
          if (ev.u[i] > r.peak_torque_Nm) {
            r.peak_torque_Nm = ev.u[i];
            r.peak_torque_t_s = t;
          }
        }
      }
      for (const auto& g : grid) {
        const Eval ev = evaluate(nominal, g, in.ud_bound_Nm, q, dq, qdd);
        r.grid_max = std::max({r.grid_max, ev.minv_d[0], ev.minv_d[1]});
      }
    }
  }
  r.v_bound = std::max(r.bound[0], r.bound[1]);
  r.v = std::ceil(2.0 * in.margin * r.v_bound) / 2.0;
  r.margin = r.v_bound > 0.0 ? r.v / r.v_bound : 0.0;
  r.torque_warning = in.torque_limit_Nm > 0.0 && r.peak_torque_Nm > in.torque_limit_Nm;
  return r;
}

}  // namespace ftsmc::study
