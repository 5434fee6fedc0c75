// An independent double-precision model of a move's ideal sliding motion
// and of the nominal torque along it, for motion_move_test: RK4 in steps of
// 1e-5 s up to T and the closed form after, model.hpp's equations in double.
#pragma once

#include <algorithm>
#include <cmath>

#include "ftsmc/motion/move.hpp"

namespace ftsmc::motion::oracle {

struct MotionD {
  double e, de, dde;
};

// S1 = 0 from t = 0: RK4 in steps of 1e-5 s up to T, the closed form after.
class IdealJointD {
 public:
  IdealJointD(const law::Params& p, double e0, double de0) : n_(p.n), T_(p.T_s), tf_(p.tf_s) {
    D_ = -(tf_ * de0 + n_ * (1.0 - std::exp(-e0)));
    A_ = D_ / (T_ * T_);
    B_ = -2.0 * A_ * T_;
    e_ = e0;
  }
  MotionD at(double t) {
    if (t >= tf_) return {0, 0, 0};
    if (t > T_) {
      advance(T_);
      const double c = std::exp(e_) - 1.0, tau = tf_ - t, tauT = tf_ - T_;
      const double u = c * std::pow(tau / tauT, n_);
      const double w = 1 + u, w1 = -n_ * u / tau, w2 = n_ * (n_ - 1) * u / (tau * tau);
      return {std::log(w), w1 / w, w2 / w - (w1 / w) * (w1 / w)};
    }
    advance(t);
    const double de = rate(t, e_);
    return {e_, de, (de - n_ * std::exp(-e_) * de - (t > T_ ? 0.0 : 2 * A_ * t + B_)) / (tf_ - t)};
  }

 private:
  double rate(double t, double e) const {
    const double a = t > T_ ? 0.0 : A_ * t * t + B_ * t + D_;
    return -(n_ * (1.0 - std::exp(-e)) + a) / (tf_ - t);
  }
  void advance(double t) {
    while (t_ < t) {
      const double h = std::min(1e-5, t - t_);
      const double k1 = rate(t_, e_), k2 = rate(t_ + h / 2, e_ + h / 2 * k1);
      const double k3 = rate(t_ + h / 2, e_ + h / 2 * k2), k4 = rate(t_ + h, e_ + h * k3);
      e_ += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      t_ += h;
    }
  }
  double n_, T_, tf_, A_, B_, D_, e_, t_ = 0.0;
};

// M0 qdd + C0 dq + G0 of the nominal arm (model.hpp's equations, in double).
inline void torque_d(const TwoLinkParams& m, const double q[2], const double dq[2], const double qdd[2], double u[2]) {
  const double c2 = std::cos(q[1]), s2 = std::sin(q[1]);
  const double m11 = (m.m1_kg + m.m2_kg) * m.l1_m * m.l1_m + m.m2_kg * m.l2_m * m.l2_m +
                     2 * m.m2_kg * m.l1_m * m.l2_m * c2;
  const double m12 = m.m2_kg * m.l2_m * m.l2_m + m.m2_kg * m.l1_m * m.l2_m * c2;
  const double m22 = m.m2_kg * m.l2_m * m.l2_m;
  const double h = m.m2_kg * m.l1_m * m.l2_m * s2;
  const double c12 = std::cos(q[0] + q[1]);
  u[0] = m11 * qdd[0] + m12 * qdd[1] - h * dq[1] * dq[0] - h * (dq[0] + dq[1]) * dq[1] +
         (m.m1_kg + m.m2_kg) * m.l1_m * m.g_mps2 * std::cos(q[0]) + m.m2_kg * m.l2_m * m.g_mps2 * c12;
  u[1] = m12 * qdd[0] + m22 * qdd[1] + h * dq[0] * dq[0] + m.m2_kg * m.l2_m * m.g_mps2 * c12;
}

// The largest |u_i| over `samples` + 1 equally spaced times of [0, D].
inline double dense_peak(const law::Params& p, const MoveRequest& r, const law::Measurement& m, int samples) {
  IdealJointD j0(p, m.q_rad[0] - r.q_target_rad[0], m.dq_radps[0]);
  IdealJointD j1(p, m.q_rad[1] - r.q_target_rad[1], m.dq_radps[1]);
  double peak = 0;
  for (int k = 0; k <= samples; ++k) {
    const double t = p.tf_s * k / samples;
    const MotionD a = j0.at(t), b = j1.at(t);
    const double q[2] = {r.q_target_rad[0] + a.e, r.q_target_rad[1] + b.e};
    const double dq[2] = {a.de, b.de}, qdd[2] = {a.dde, b.dde};
    double u[2];
    torque_d(p.nominal, q, dq, qdd, u);
    peak = std::max({peak, std::fabs(u[0]), std::fabs(u[1])});
  }
  return peak;
}

}  // namespace ftsmc::motion::oracle
