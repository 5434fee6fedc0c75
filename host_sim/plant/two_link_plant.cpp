#include "two_link_plant.hpp"

#include <cmath>
#include <cstring>

namespace ftsmc::plant {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
}  // namespace

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const Vec2d& a, const Vec2d& b) { return same_bits(a[0], b[0]) && same_bits(a[1], b[1]); }
bool same_bits(const TwoLinkPlant::State& a, const TwoLinkPlant::State& b) {
  return same_bits(a.q_rad, b.q_rad) && same_bits(a.dq_radps, b.dq_radps) && same_bits(a.t_s, b.t_s);
}

TwoLinkPlant::Params TwoLinkPlant::Params::from(const TwoLinkParams& p, bool disturbance) {
  Params r;
  r.m1_kg = static_cast<double>(p.m1_kg);
  r.m2_kg = static_cast<double>(p.m2_kg);
  r.l1_m = static_cast<double>(p.l1_m);
  r.l2_m = static_cast<double>(p.l2_m);
  r.g_mps2 = static_cast<double>(p.g_mps2);
  r.disturbance = disturbance;
  return r;
}

TwoLinkPlant::State TwoLinkPlant::paper_initial_state() {
  State s;
  s.q_rad = {70.0 * kDeg, 50.0 * kDeg};
  s.dq_radps = {20.0 * kDeg, -20.0 * kDeg};
  s.t_s = 0.0;
  return s;
}

TwoLinkPlant::Terms TwoLinkPlant::terms(const Vec2d& q, const Vec2d& dq) const {
  const double m1 = p_.m1_kg, m2 = p_.m2_kg, l1 = p_.l1_m, l2 = p_.l2_m, g = p_.g_mps2;
  const double c2 = std::cos(q[1]);
  const double s2 = std::sin(q[1]);
  Terms t;
  t.M11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2;
  t.M12 = m2 * l2 * l2 + m2 * l1 * l2 * c2;
  t.M22 = m2 * l2 * l2;
  const double h = m2 * l1 * l2 * s2;
  // C = [[-h dphi, -h (dtheta + dphi)], [h dtheta, 0]]
  t.Cdq = {-h * dq[1] * dq[0] - h * (dq[0] + dq[1]) * dq[1], h * dq[0] * dq[0]};
  // Gradient of P = g ((m1 + m2) l1 sin(theta) + m2 l2 sin(theta + phi)).
  const double c12 = std::cos(q[0] + q[1]);
  t.G = {g * ((m1 + m2) * l1 * std::cos(q[0]) + m2 * l2 * c12), g * m2 * l2 * c12};
  return t;
}

Vec2d TwoLinkPlant::disturbance(double t_s) const {
  if (!p_.disturbance) return {0.0, 0.0};
  return {p_.ud_amp_Nm[0] * std::sin(t_s + p_.ud_phase_rad[0]),
          p_.ud_amp_Nm[1] * std::sin(t_s + p_.ud_phase_rad[1])};
}

Vec2d TwoLinkPlant::acceleration(double t_s, const Vec2d& q, const Vec2d& dq,
                                 const Vec2d& u_Nm) const {
  return acceleration_with(disturbance(t_s), q, dq, u_Nm);
}

Vec2d TwoLinkPlant::acceleration_with(const Vec2d& ud, const Vec2d& q, const Vec2d& dq,
                                      const Vec2d& u_Nm) const {
  const Terms t = terms(q, dq);
  const double r0 = u_Nm[0] + ud[0] - t.Cdq[0] - t.G[0] - p_.friction_Nms * dq[0];
  const double r1 = u_Nm[1] + ud[1] - t.Cdq[1] - t.G[1] - p_.friction_Nms * dq[1];
  // M is positive definite for positive masses and lengths: det > 0.
  const double det = t.M11 * t.M22 - t.M12 * t.M12;
  return {(t.M22 * r0 - t.M12 * r1) / det, (t.M11 * r1 - t.M12 * r0) / det};
}

void TwoLinkPlant::step(double dt_s, const Vec2d& u_Nm) {
  const uint32_t n = p_.substeps == 0 ? 1 : p_.substeps;
  const double h = dt_s / static_cast<double>(n);
  const double t0 = s_.t_s;
  // u_d(t) is a pure function of t: k2 and k3 share their time, and the end
  // of one sub-step is often (not always: t0 + k h + h vs t0 + (k + 1) h)
  // the start of the next. Each is computed once per distinct time, compared
  // bit for bit, so the result is the same as calling disturbance() at each
  // of the four evaluations (two libm sin per call; docs/benchmarks.md).
  double ud_end_t = 0.0;
  Vec2d ud_end{0.0, 0.0};
  bool have_end = false;
  for (uint32_t k = 0; k < n; ++k) {
    const double t = t0 + static_cast<double>(k) * h;
    const Vec2d q = s_.q_rad, dq = s_.dq_radps;
    auto add = [](const Vec2d& a, const Vec2d& b, double s) {
      return Vec2d{a[0] + s * b[0], a[1] + s * b[1]};
    };
    const Vec2d ud_t = have_end && same_bits(ud_end_t, t) ? ud_end : disturbance(t);
    const Vec2d ud_mid = disturbance(t + h / 2);
    ud_end_t = t + h;
    ud_end = disturbance(ud_end_t);
    have_end = true;
    const Vec2d k1q = dq;
    const Vec2d k1v = acceleration_with(ud_t, q, dq, u_Nm);
    const Vec2d k2q = add(dq, k1v, h / 2);
    const Vec2d k2v = acceleration_with(ud_mid, add(q, k1q, h / 2), k2q, u_Nm);
    const Vec2d k3q = add(dq, k2v, h / 2);
    const Vec2d k3v = acceleration_with(ud_mid, add(q, k2q, h / 2), k3q, u_Nm);
    const Vec2d k4q = add(dq, k3v, h);
    const Vec2d k4v = acceleration_with(ud_end, add(q, k3q, h), k4q, u_Nm);
    for (int i = 0; i < 2; ++i) {
      s_.q_rad[i] = q[i] + h / 6.0 * (k1q[i] + 2.0 * k2q[i] + 2.0 * k3q[i] + k4q[i]);
      s_.dq_radps[i] = dq[i] + h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
    }
  }
  s_.t_s = t0 + dt_s;
}

double TwoLinkPlant::energy_J() const {
  const Terms t = terms(s_.q_rad, s_.dq_radps);
  const Vec2d& dq = s_.dq_radps;
  const double ke = 0.5 * (t.M11 * dq[0] * dq[0] + 2.0 * t.M12 * dq[0] * dq[1] + t.M22 * dq[1] * dq[1]);
  const double pe = p_.g_mps2 * ((p_.m1_kg + p_.m2_kg) * p_.l1_m * std::sin(s_.q_rad[0]) +
                                 p_.m2_kg * p_.l2_m * std::sin(s_.q_rad[0] + s_.q_rad[1]));
  return ke + pe;
}

}  // namespace ftsmc::plant
