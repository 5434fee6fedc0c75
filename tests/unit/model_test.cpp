// The hand-coded float model against physics: symmetry and definiteness of
// M, skew-symmetry of dM/dt - 2C, gravity as the gradient of the potential,
// and energy conservation of the unforced plant.
#include <gtest/gtest.h>

#include <cmath>

#include "ftsmc/model.hpp"
#include "two_link_plant.hpp"

namespace ftsmc {
namespace {

constexpr float kPi = 3.14159265f;

template <typename F>
void for_grid(F f) {
  // 13 x 13 angles over a full turn each, and a few speeds.
  for (int i = 0; i <= 12; ++i) {
    for (int j = 0; j <= 12; ++j) {
      const Vec2 q{-kPi + static_cast<float>(i) * kPi / 6.0f,
                   -kPi + static_cast<float>(j) * kPi / 6.0f};
      f(q);
    }
  }
}

TEST(ModelTest, InertiaIsSymmetricPositiveDefiniteOverAGridOfAngles) {
  for (const TwoLinkParams& p : {kPaperTrueModel, kPaperNominalModel}) {
    for_grid([&](const Vec2& q) {
      const Mat2 M = inertia(p, q);
      EXPECT_EQ(M.a01, M.a10);
      EXPECT_GT(M.a00, 0.0f);
      // det M = m1 m2 l1^2 l2^2 + m2^2 l1^2 l2^2 sin^2(phi) >= m1 m2 l1^2 l2^2.
      const float det_min = p.m1_kg * p.m2_kg * p.l1_m * p.l1_m * p.l2_m * p.l2_m;
      EXPECT_GE(M.det(), det_min * (1.0f - 1e-5f));
    });
  }
}

TEST(ModelTest, InertiaDerivativeMinusTwoCorilisIsSkewSymmetric) {
  const TwoLinkParams& p = kPaperTrueModel;
  for_grid([&](const Vec2& q) {
    const Vec2 dq{0.7f, -1.3f};
    // dM/dt = dM/dphi * dphi, by central differences in phi.
    const float h = 1e-3f;
    const Mat2 Mp = inertia(p, Vec2{q[0], q[1] + h});
    const Mat2 Mm = inertia(p, Vec2{q[0], q[1] - h});
    const float k = dq[1] / (2.0f * h);
    const Mat2 dM{(Mp.a00 - Mm.a00) * k, (Mp.a01 - Mm.a01) * k, (Mp.a10 - Mm.a10) * k,
                  (Mp.a11 - Mm.a11) * k};
    const Mat2 C = coriolis(p, q, dq);
    const Mat2 N{dM.a00 - 2.0f * C.a00, dM.a01 - 2.0f * C.a01, dM.a10 - 2.0f * C.a10,
                 dM.a11 - 2.0f * C.a11};
    // Skew: zero diagonal, N01 = -N10. Tolerance: the finite difference has
    // an O(h^2) = 1e-6 relative error on entries of size ~1.
    EXPECT_NEAR(N.a00, 0.0f, 2e-3f);
    EXPECT_NEAR(N.a11, 0.0f, 2e-3f);
    EXPECT_NEAR(N.a01 + N.a10, 0.0f, 2e-3f);
  });
}

TEST(ModelTest, GravityIsTheGradientOfThePotentialEnergy) {
  const TwoLinkParams& p = kPaperTrueModel;
  for_grid([&](const Vec2& q) {
    const float h = 1e-2f;
    const Vec2 G = gravity(p, q);
    for (int i = 0; i < 2; ++i) {
      Vec2 qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const float grad = (potential_energy_J(p, qp) - potential_energy_J(p, qm)) / (2.0f * h);
      // Central difference error ~ h^2/6 |P'''| ~ 2e-4 of |P| ~ 17 J; float
      // cancellation ~ 17 J * 1e-7 / 0.02 ~ 1e-4 N m.
      EXPECT_NEAR(G[i], grad, 5e-3f) << "joint " << i << " at q = " << q[0] << ", " << q[1];
    }
  });
}

TEST(ModelTest, FloatModelMatchesTheIndependentDoublePlant) {
  plant::TwoLinkPlant pl(plant::TwoLinkPlant::Params::from(kPaperTrueModel),
                         plant::TwoLinkPlant::State{});
  for_grid([&](const Vec2& q) {
    const Vec2 dq{1.1f, -0.4f};
    const DynamicsTerms t = terms(kPaperTrueModel, q, dq);
    const auto d = pl.terms({q[0], q[1]}, {dq[0], dq[1]});
    EXPECT_NEAR(t.M.a00, d.M11, 1e-5);
    EXPECT_NEAR(t.M.a01, d.M12, 1e-5);
    EXPECT_NEAR(t.M.a11, d.M22, 1e-5);
    EXPECT_NEAR(t.Cdq[0], d.Cdq[0], 1e-5);
    EXPECT_NEAR(t.Cdq[1], d.Cdq[1], 1e-5);
    EXPECT_NEAR(t.G[0], d.G[0], 2e-5);
    EXPECT_NEAR(t.G[1], d.G[1], 2e-5);
  });
}

double relative_energy_drift(plant::TwoLinkPlant& pl, double duration_s) {
  const double e0 = pl.energy_J();
  double worst = 0.0;
  for (int k = 0; k < static_cast<int>(duration_s * 1000.0); ++k) {
    pl.step(1e-3, {0.0, 0.0});
    worst = std::max(worst, std::fabs(pl.energy_J() - e0) / std::fabs(e0));
  }
  return worst;
}

TEST(ModelTest, UnforcedPlantConservesEnergyOverTenSeconds) {
  plant::TwoLinkPlant::Params p = plant::TwoLinkPlant::Params::from(kPaperTrueModel, false);
  plant::TwoLinkPlant pl(p, plant::TwoLinkPlant::paper_initial_state());
  // RK4 at 0.1 ms sub-steps: the global error is ~h^4 |E| ~ 1e-16 |E| per
  // unit time; 1e-6 leaves room for the chaotic double pendulum's growth.
  EXPECT_LT(relative_energy_drift(pl, 10.0), 1e-6);
}

// The same check on the paper's printed gravity (cos(phi) in g1): that
// torque field is not conservative, and the check sees it. This shows the
// energy test can fail and why the project deviates from the print.
TEST(ModelTest, PaperPrintedGravityWouldNotConserveEnergy) {
  struct PrintedGravityPlant {
    plant::TwoLinkPlant base;
    double energy_drift(double duration_s) {
      // Integrate with the printed g1 = (m1 + m2) l1 cos(phi) + m2 l2 cos(theta + phi).
      const auto& P = base.params();
      auto accel = [&](const plant::Vec2d& q, const plant::Vec2d& dq) {
        auto t = base.terms(q, dq);
        const double c12 = std::cos(q[0] + q[1]);
        t.G[0] = P.g_mps2 * ((P.m1_kg + P.m2_kg) * P.l1_m * std::cos(q[1]) + P.m2_kg * P.l2_m * c12);
        const double r0 = -t.Cdq[0] - t.G[0], r1 = -t.Cdq[1] - t.G[1];
        const double det = t.M11 * t.M22 - t.M12 * t.M12;
        return plant::Vec2d{(t.M22 * r0 - t.M12 * r1) / det, (t.M11 * r1 - t.M12 * r0) / det};
      };
      plant::Vec2d q = base.state().q_rad, dq = base.state().dq_radps;
      auto energy = [&]() {
        // Potential of the conservative part; any consistent P shows the drift.
        plant::TwoLinkPlant::State s{q, dq, 0.0};
        base.set_state(s);
        return base.energy_J();
      };
      const double e0 = energy();
      double worst = 0.0;
      const double h = 1e-4;
      for (int k = 0; k < static_cast<int>(duration_s / h); ++k) {
        auto add = [](const plant::Vec2d& a, const plant::Vec2d& b, double s) {
          return plant::Vec2d{a[0] + s * b[0], a[1] + s * b[1]};
        };
        const auto k1v = accel(q, dq);
        const auto k2q = add(dq, k1v, h / 2);
        const auto k2v = accel(add(q, dq, h / 2), k2q);
        const auto k3q = add(dq, k2v, h / 2);
        const auto k3v = accel(add(q, k2q, h / 2), k3q);
        const auto k4q = add(dq, k3v, h);
        const auto k4v = accel(add(q, k3q, h), k4q);
        for (int i = 0; i < 2; ++i) {
          q[i] += h / 6 * (dq[i] + 2 * k2q[i] + 2 * k3q[i] + k4q[i]);
          dq[i] += h / 6 * (k1v[i] + 2 * k2v[i] + 2 * k3v[i] + k4v[i]);
        }
        worst = std::max(worst, std::fabs(energy() - e0) / std::fabs(e0));
      }
      return worst;
    }
  };
  PrintedGravityPlant p{plant::TwoLinkPlant(plant::TwoLinkPlant::Params::from(kPaperTrueModel, false),
                                            plant::TwoLinkPlant::paper_initial_state())};
  EXPECT_GT(p.energy_drift(10.0), 1e-2);
}

}  // namespace
}  // namespace ftsmc
