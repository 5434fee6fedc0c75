// The benchmark's comparators (not the study's baselines, firmware/include/ftsmc/baselines.hpp):
// what a user would otherwise link or write, on the same work as ours, for
// the benchmark (bench_law.cpp) and its cross-check tests. Host only: double,
// heap (Eigen's dynamic matrices, KDL) are fine here, never in firmware/.
//
//  - KDL: the paper's two-link chain in Orocos KDL. ChainDynParam gives
//    M(q), C(q, dq) dq and G(q) by recursive Newton-Euler; the model the law
//    needs per step is those three plus M^-1 applied to a vector (Eigen LU).
//  - A plain Eigen law: the law (31)/(32) written directly with
//    Eigen::MatrixXf/VectorXf (dynamic size) or Matrix2f/Vector2f (fixed),
//    the way a user would write it from the paper: std::pow for |dq~|^beta,
//    std::cos/sin for the model, no input validation and no guards beyond
//    the paper's tau_min.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "ftsmc/law.hpp"
#include "ftsmc/model.hpp"
#include "ftsmc/reference.hpp"

#ifdef FTSMC_HAVE_KDL
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#endif

namespace ftsmc::bench {

#ifdef FTSMC_HAVE_KDL
// Conventions, checked by KdlCrossCheck (kdl_crosscheck_test.cpp) and by
// ftsmc-bench before it times anything:
//  - joints rotate about z; link i lies along the x axis of its joint frame
//    (q = 0: the arm stretched along +x, horizontal), so q1 is the first
//    link's angle from the horizontal and q2 is relative to link 1, as in
//    model.hpp;
//  - point masses at the link ends, the paper's r_i = l_i. A segment's
//    inertia is expressed in its tip frame (KDL's RNE uses the tip pose
//    X_i), which already sits at (l, 0, 0): RigidBodyInertia(m, cog = 0,
//    zero rotational inertia). cog = (l, 0, 0) would put the mass at 2 l
//    (M22 = 4 m2 l2^2: the check catches it);
//  - gravity is the vector (0, -g, 0) (down is -y). KDL's JntToGravity then
//    returns the torque that holds the arm against gravity, our G(q) =
//    dP/dq with P = g ((m1 + m2) l1 sin q1 + m2 l2 sin(q1 + q2)): same sign;
//  - JntToCoriolis returns the vector C(q, dq) dq (our Cdq), not the matrix.
//    The C matrix itself is not unique; C dq is, so the check is on C dq.
struct KdlArm {
  KDL::Chain chain;
  KDL::ChainDynParam dyn;
  KDL::JntArray q{2}, dq{2}, cdq{2}, g{2};
  KDL::JntSpaceInertiaMatrix M{2};

  static KDL::Chain make_chain(const TwoLinkParams& p) {
    KDL::Chain c;
    const double l1 = static_cast<double>(p.l1_m), l2 = static_cast<double>(p.l2_m);
    c.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame(KDL::Vector(l1, 0, 0)),
                              KDL::RigidBodyInertia(static_cast<double>(p.m1_kg), KDL::Vector::Zero(),
                                                    KDL::RotationalInertia(0, 0, 0, 0, 0, 0))));
    c.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame(KDL::Vector(l2, 0, 0)),
                              KDL::RigidBodyInertia(static_cast<double>(p.m2_kg), KDL::Vector::Zero(),
                                                    KDL::RotationalInertia(0, 0, 0, 0, 0, 0))));
    return c;
  }
  explicit KdlArm(const TwoLinkParams& p)
      : chain(make_chain(p)), dyn(chain, KDL::Vector(0, -static_cast<double>(p.g_mps2), 0)) {}

  // M, C dq and G at (q, dq); false if KDL reports an error.
  bool eval(double q1, double q2, double dq1, double dq2) {
    q(0) = q1;
    q(1) = q2;
    dq(0) = dq1;
    dq(1) = dq2;
    return dyn.JntToMass(q, M) >= 0 && dyn.JntToCoriolis(q, dq, cdq) >= 0 &&
           dyn.JntToGravity(q, g) >= 0;
  }
};

// Largest relative difference between our float model terms (`ours`) and
// KDL's (built from `kdl_model`) over a grid of states, per term (M, C dq,
// G): max over states of max_abs(ours - kdl) / max(max_abs(kdl), 1 % of the
// term's largest max_abs over the grid). Relative per state, except near a
// zero of the term (G at cos q1 = cos(q1 + q2) = 0, C dq at dq = 0), where
// a float angle (ulp 2.4e-7 at pi) already moves cos by ~1e-7 absolute and
// no relative bound makes sense; there the bound is 1e-5 of 1 % of the
// term's scale. KDL is evaluated at the double value of the float state.
struct Agreement {
  double M = 0, Cdq = 0, G = 0;
  int states = 0;
  bool kdl_ok = true;
  double worst() const { return std::max(M, std::max(Cdq, G)); }
};

inline Agreement kdl_agreement(const TwoLinkParams& ours, const TwoLinkParams& kdl_model) {
  KdlArm arm(kdl_model);
  Agreement a;
  constexpr int kQ = 25;  // q1, q2 in [-pi, pi]: 25 x 25 angles
  const float kDq[] = {-3.0f, -0.5f, 0.0f, 0.7f, 2.5f};  // rad/s, 5 x 5 speeds
  struct Row { double d[3], n[3]; };
  static Row rows[kQ * kQ * 25];
  double big[3] = {0, 0, 0};
  for (int i = 0; i < kQ; ++i) {
    for (int j = 0; j < kQ; ++j) {
      for (float w1 : kDq) {
        for (float w2 : kDq) {
          const Vec2 q{-3.1415927f + 6.2831853f * static_cast<float>(i) / (kQ - 1),
                       -3.1415927f + 6.2831853f * static_cast<float>(j) / (kQ - 1)};
          const Vec2 dq{w1, w2};
          const DynamicsTerms t = terms(ours, q, dq);
          if (!arm.eval(q[0], q[1], dq[0], dq[1])) a.kdl_ok = false;
          Row& r = rows[a.states++];
          r.d[0] = std::max({std::fabs(t.M.a00 - arm.M(0, 0)), std::fabs(t.M.a01 - arm.M(0, 1)),
                             std::fabs(t.M.a10 - arm.M(1, 0)), std::fabs(t.M.a11 - arm.M(1, 1))});
          r.n[0] = std::max({std::fabs(arm.M(0, 0)), std::fabs(arm.M(0, 1)), std::fabs(arm.M(1, 1))});
          r.d[1] = std::max(std::fabs(t.Cdq[0] - arm.cdq(0)), std::fabs(t.Cdq[1] - arm.cdq(1)));
          r.n[1] = std::max(std::fabs(arm.cdq(0)), std::fabs(arm.cdq(1)));
          r.d[2] = std::max(std::fabs(t.G[0] - arm.g(0)), std::fabs(t.G[1] - arm.g(1)));
          r.n[2] = std::max(std::fabs(arm.g(0)), std::fabs(arm.g(1)));
          for (int k = 0; k < 3; ++k) big[k] = std::max(big[k], r.n[k]);
        }
      }
    }
  }
  double* out[3] = {&a.M, &a.Cdq, &a.G};
  for (int s = 0; s < a.states; ++s) {
    for (int k = 0; k < 3; ++k) {
      *out[k] = std::max(*out[k], rows[s].d[k] / std::max(rows[s].n[k], 1e-2 * big[k]));
    }
  }
  return a;
}
#endif

// The law, plainly, on Eigen types. Mat/Vec: MatrixXf/VectorXf or
// Matrix2f/Vector2f. Returns the torque; `s_out` gets the sliding variable.
template <class Mat, class Vec>
Vec eigen_law(const law::Params& p, const law::State& st, float t, const Vec& q, const Vec& dq,
              const Vec& qd, const Vec& dqd, const Vec& ddqd, Vec& s_out) {
  const TwoLinkParams& m = p.nominal;
  const Vec e = q - qd;
  const Vec de = dq - dqd;
  Vec s(2), accel(2);
  float eps = p.eps;
  if (t <= p.tf_s) {
    const float tf_minus_t = p.tf_s - t;
    const float tau = std::max(tf_minus_t, p.tau_min_s);
    Vec a = Vec::Zero(2), ad = Vec::Zero(2);
    if (t <= p.T_s) {
      for (int i = 0; i < 2; ++i) {
        a(i) = st.A[i] * t * t + st.B[i] * t + st.D[i];
        ad(i) = 2.0f * st.A[i] * t + st.B[i];
      }
    }
    const Vec ex = (-e).array().exp().matrix();
    s = de * tf_minus_t + (p.n * (1.0f - ex.array())).matrix() + a;
    accel = ddqd + ((de.array() * (1.0f - p.n * ex.array())).matrix() - ad) / tau;
    eps = std::max(p.eps, p.layer_dt_s * tf_minus_t * p.v);
  } else {
    const float beta = static_cast<float>(p.beta_p1) / static_cast<float>(p.beta_p2);
    for (int i = 0; i < 2; ++i) {
      const float a = std::fabs(de(i));
      const float sg = de(i) > 0.0f ? 1.0f : (de(i) < 0.0f ? -1.0f : 0.0f);
      s(i) = e(i) + p.K * std::pow(a, beta) * sg;
      accel(i) = ddqd(i) - sg * std::pow(a, 2.0f - beta) / (p.K * beta);
    }
    if (p.ntsmc_layer == law::NtsmcLayer::kScaledByOneOverN) eps = p.eps / p.n;
  }
  const Vec sat = (s.array() / (s.array().abs() + eps)).matrix();
  const float c1 = std::cos(q(0)), c2 = std::cos(q(1)), s2 = std::sin(q(1)),
              c12 = std::cos(q(0) + q(1));
  const float h = m.m2_kg * m.l1_m * m.l2_m * s2;
  Mat M(2, 2), C(2, 2);
  M << (m.m1_kg + m.m2_kg) * m.l1_m * m.l1_m + m.m2_kg * m.l2_m * m.l2_m +
           2.0f * m.m2_kg * m.l1_m * m.l2_m * c2,
      m.m2_kg * m.l2_m * m.l2_m + m.m2_kg * m.l1_m * m.l2_m * c2,
      m.m2_kg * m.l2_m * m.l2_m + m.m2_kg * m.l1_m * m.l2_m * c2, m.m2_kg * m.l2_m * m.l2_m;
  C << -h * dq(1), -h * (dq(0) + dq(1)), h * dq(0), 0.0f;
  Vec G(2);
  G << m.g_mps2 * ((m.m1_kg + m.m2_kg) * m.l1_m * c1 + m.m2_kg * m.l2_m * c12),
      m.g_mps2 * m.m2_kg * m.l2_m * c12;
  s_out = s;
  return M * (accel - p.v * sat) + C * dq + G;
}

// The law's parameters the comparisons use: the bus tuning
// (docs/paper-reproduction.md section 4), armed on the paper's x0.
inline law::Params compare_params() {
  law::Params p = law::kPaperParams;
  p.v = 19.5f;
  p.ntsmc_layer = law::NtsmcLayer::kScaledByOneOverN;
  p.layer_dt_s = 0.004f;
  p.eps = 0.01f;
  return p;
}
inline law::Measurement paper_x0() {
  return {{1.2217305f, 0.8726646f}, {0.34906584f, -0.34906584f}};
}

// The torque of ours and of the Eigen law on `states` states along the
// paper's scenario (t = 10 s k / states, all three phases), with tracking
// errors up to 5e-2 rad and 0.2 rad/s around the reference. Worst
// |u_eigen - u_ours| [N m] and worst |s_eigen - s_ours| / (1 + |s_ours|).
struct LawAgreement {
  double du_Nm = 0, ds_rel = 0;
  int states = 0;
  bool ours_ok = true;
};
// The bound on du: the torque is a sum of terms up to v |M0| ~ 19.5 x 2.1
// = 42 N m; float rounds each to 6e-8 relative and the two codes order the
// operations differently (std::pow twice vs one powf, std::cos vs our
// sin_cos): 1e-5 of 42 N m. Observed: 3.4e-5 N m.
constexpr double kLawTorqueTol_Nm = 4.2e-4;
constexpr double kLawSTolRel = 1e-5;

template <class Mat, class Vec>
LawAgreement eigen_law_agreement(const law::Params& p, int states) {
  const PaperReference ref;
  law::State st;
  LawAgreement a;
  if (law::arm(p, st, paper_x0(), ref.sample(0.0f)) != law::Fault::kNone) {
    a.ours_ok = false;
    return a;
  }
  for (int k = 1; k <= states; ++k) {
    const float t = 10.0f * static_cast<float>(k) / static_cast<float>(states);
    const RefSample r = ref.sample(t);
    const float w = static_cast<float>(k % 7 - 3);
    const law::Measurement m{r.q_rad + Vec2{1.7e-2f * w, -5e-2f / (1.0f + w * w)},
                             r.dq_radps + Vec2{0.2f / (1.0f + w * w), 6.6e-2f * w}};
    const law::Command c = law::step(p, st, t, m, r);
    if (c.fault != law::Fault::kNone) a.ours_ok = false;
    Vec q(2), dq(2), qd(2), dqd(2), ddqd(2), s(2);
    q << m.q_rad[0], m.q_rad[1];
    dq << m.dq_radps[0], m.dq_radps[1];
    qd << r.q_rad[0], r.q_rad[1];
    dqd << r.dq_radps[0], r.dq_radps[1];
    ddqd << r.ddq_radps2[0], r.ddq_radps2[1];
    const Vec u = eigen_law<Mat, Vec>(p, st, t, q, dq, qd, dqd, ddqd, s);
    for (int i = 0; i < 2; ++i) {
      a.du_Nm = std::max(a.du_Nm, std::fabs(static_cast<double>(u(i) - c.torque_Nm[i])));
      a.ds_rel = std::max(a.ds_rel, std::fabs(static_cast<double>(s(i) - c.s[i])) /
                                        (1.0 + std::fabs(static_cast<double>(c.s[i]))));
    }
    ++a.states;
  }
  return a;
}

}  // namespace ftsmc::bench
