// The benchmark's comparators do the same work as ours (tests/bench/comparators.hpp):
// KDL's model terms agree with our float model to 1e-5 relative over a grid
// of states, and the plain Eigen law gives our law's torque to float
// tolerance. ftsmc-bench runs the same checks before it times anything.
#include <gtest/gtest.h>

#include "comparators.hpp"
#include "ftsmc/reference.hpp"

namespace ftsmc::bench {
namespace {

#ifdef FTSMC_HAVE_KDL
TEST(KdlCrossCheck, KdlModelTermsAgreeWithOursToOneInHundredThousandOverAGrid) {
  for (const TwoLinkParams& m : {kPaperTrueModel, kPaperNominalModel}) {
    const Agreement a = kdl_agreement(m, m);
    ASSERT_TRUE(a.kdl_ok);
    EXPECT_EQ(a.states, 25 * 25 * 5 * 5);
    // float model vs double KDL: a few float roundings (6e-8 each) on
    // products of O(1) terms; 1e-5 is the bound.
    EXPECT_LE(a.M, 1e-5);
    EXPECT_LE(a.Cdq, 1e-5);
    EXPECT_LE(a.G, 1e-5);
    std::printf("largest relative difference over %d states: M %.2g, C dq %.2g, G %.2g\n", a.states,
                a.M, a.Cdq, a.G);
  }
}

// The check must be able to fail: a chain with other masses (the true
// plant against the nominal model, 40 % and 38 % off) or with the links'
// lengths swapped is far outside 1e-5 on every term it changes.
TEST(KdlCrossCheck, AgreementCheckRejectsAnotherArm) {
  const Agreement masses = kdl_agreement(kPaperNominalModel, kPaperTrueModel);
  EXPECT_GT(masses.M, 0.1);
  EXPECT_GT(masses.Cdq, 0.1);
  EXPECT_GT(masses.G, 0.1);
  TwoLinkParams swapped = kPaperTrueModel;
  swapped.l1_m = kPaperTrueModel.l2_m;
  swapped.l2_m = kPaperTrueModel.l1_m;
  EXPECT_GT(kdl_agreement(swapped, kPaperTrueModel).worst(), 0.1);
}
#endif

template <class Mat, class Vec>
void expect_eigen_law_matches_ours() {
  const LawAgreement a = eigen_law_agreement<Mat, Vec>(compare_params(), 1000);
  ASSERT_TRUE(a.ours_ok);
  EXPECT_EQ(a.states, 1000);
  EXPECT_LE(a.du_Nm, kLawTorqueTol_Nm);
  EXPECT_LE(a.ds_rel, kLawSTolRel);
  std::printf("largest |u_eigen - u_ours| over %d states: %.3g N m, |ds|/(1+|s|) %.3g\n", a.states,
              a.du_Nm, a.ds_rel);
}

TEST(EigenLaw, DynamicSizeEigenLawGivesOurTorqueToFloatTolerance) {
  expect_eigen_law_matches_ours<Eigen::MatrixXf, Eigen::VectorXf>();
}

TEST(EigenLaw, FixedSizeEigenLawGivesOurTorqueToFloatTolerance) {
  expect_eigen_law_matches_ours<Eigen::Matrix2f, Eigen::Vector2f>();
}

// The Eigen law must be able to disagree: with the paper's v = 5 in place
// of 19.5 its torque differs from ours by far more than the tolerance.
TEST(EigenLaw, ComparisonSeesADifferentGain) {
  // Through the same agreement function the bench uses: ours at v = 19.5,
  // the Eigen law at v = 5 is far outside the tolerance.
  {
    law::Params p = compare_params();
    const PaperReference ref;
    law::State st;
    ASSERT_EQ(law::arm(p, st, paper_x0(), ref.sample(0.0f)), law::Fault::kNone);
  }
  law::Params p = law::kPaperParams;
  p.v = 19.5f;
  const PaperReference ref;
  law::State st;
  const law::Measurement m0{{1.2217305f, 0.8726646f}, {0.34906584f, -0.34906584f}};
  ASSERT_EQ(law::arm(p, st, m0, ref.sample(0.0f)), law::Fault::kNone);
  const RefSample r = ref.sample(3.0f);
  const law::Measurement m{r.q_rad + Vec2{1e-2f, -1e-2f}, r.dq_radps};
  const law::Command c = law::step(p, st, 3.0f, m, r);
  law::Params other = p;
  other.v = 5.0f;
  Eigen::Vector2f q(m.q_rad[0], m.q_rad[1]), dq(m.dq_radps[0], m.dq_radps[1]),
      qd(r.q_rad[0], r.q_rad[1]), dqd(r.dq_radps[0], r.dq_radps[1]),
      ddqd(r.ddq_radps2[0], r.ddq_radps2[1]), s;
  const Eigen::Vector2f u = eigen_law<Eigen::Matrix2f, Eigen::Vector2f>(other, st, 3.0f, q, dq, qd, dqd, ddqd, s);
  EXPECT_GT(std::max(std::fabs(u(0) - c.torque_Nm[0]), std::fabs(u(1) - c.torque_Nm[1])), 1.0f);
}

}  // namespace
}  // namespace ftsmc::bench
