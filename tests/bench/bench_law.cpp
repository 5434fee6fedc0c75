// Speed of the control step per phase and of its parts, on the host.
// Not a test: figures to compare within one run (tests/bench/run-bench
// prints ratios). The cycle counts on the MCU are in toolchain/bench-insns.sh.
#include <benchmark/benchmark.h>

#include "closed_loop.hpp"
#include "trajectory.hpp"
#include "two_link_plant.hpp"
#include "ftsmc/law.hpp"
#ifdef FTSMC_HAVE_EIGEN
#include <Eigen/Dense>

#include "comparators.hpp"
#endif
#include <cstdio>

namespace {

using namespace ftsmc;

struct Fixture {
  law::Params p;
  law::State s;
  PaperReference ref;
  Fixture() {
    p.v = 19.5f;
    const law::Measurement m{{1.2217305f, 0.8726646f}, {0.34906584f, -0.34906584f}};
    law::arm(p, s, m, ref.sample(0.0f));
  }
};

void step_at(benchmark::State& st, float t) {
  Fixture f;
  const RefSample r = f.ref.sample(t);
  law::Measurement m{r.q_rad + Vec2{1e-3f, -2e-3f}, r.dq_radps + Vec2{1e-3f, 1e-3f}};
  for (auto _ : st) {
    benchmark::DoNotOptimize(m);
    const law::Command c = law::step(f.p, f.s, t, m, r);
    benchmark::DoNotOptimize(c);
  }
}

void BM_StepTvsmcReaching(benchmark::State& st) { step_at(st, 0.5f); }
void BM_StepTvsmc(benchmark::State& st) { step_at(st, 3.0f); }
void BM_StepNtsmc(benchmark::State& st) { step_at(st, 7.0f); }

void BM_ReferenceSample(benchmark::State& st) {
  PaperReference ref;
  float t = 1.0f;
  for (auto _ : st) {
    benchmark::DoNotOptimize(t);
    benchmark::DoNotOptimize(ref.sample(t));
  }
}

void BM_ModelTerms(benchmark::State& st) {
  Vec2 q{0.3f, 0.7f}, dq{0.1f, -0.2f};
  for (auto _ : st) {
    benchmark::DoNotOptimize(q);
    benchmark::DoNotOptimize(terms(kPaperNominalModel, q, dq));
  }
}

void BM_Solve2(benchmark::State& st) {
  const Mat2 A = inertia(kPaperNominalModel, Vec2{0.3f, 0.7f});
  Vec2 b{1.0f, 2.0f}, x;
  for (auto _ : st) {
    benchmark::DoNotOptimize(b);
    benchmark::DoNotOptimize(solve2(A, b, x));
    benchmark::DoNotOptimize(x);
  }
}

#ifdef FTSMC_HAVE_EIGEN
void BM_EigenSolve2(benchmark::State& st) {
  const Mat2 A = inertia(kPaperNominalModel, Vec2{0.3f, 0.7f});
  Eigen::Matrix2f E;
  E << A.a00, A.a01, A.a10, A.a11;
  Eigen::Vector2f b(1.0f, 2.0f);
  for (auto _ : st) {
    benchmark::DoNotOptimize(b.data());
    Eigen::Vector2f x = E.partialPivLu().solve(b);
    benchmark::DoNotOptimize(x.data());
  }
}
BENCHMARK(BM_EigenSolve2);

// Our model as the law uses it: M, C dq, G and one 2x2 solve M x = b, on
// the state of BM_ModelTerms. KDL below does the same work.
void BM_OurModelAndSolve(benchmark::State& st) {
  Vec2 q{0.3f, 0.7f}, dq{0.1f, -0.2f}, u{1.0f, 2.0f}, x;
  for (auto _ : st) {
    benchmark::DoNotOptimize(q);
    const DynamicsTerms t = terms(kPaperNominalModel, q, dq);
    benchmark::DoNotOptimize(solve2(t.M, u - t.Cdq - t.G, x));
    benchmark::DoNotOptimize(x);
  }
}
BENCHMARK(BM_OurModelAndSolve);

// The plain Eigen law on the inputs of BM_StepTvsmc / BM_StepNtsmc.
template <class Mat, class Vec>
void eigen_law_at(benchmark::State& st, float t) {
  const law::Params p = bench::compare_params();
  law::State s;
  const PaperReference ref;
  law::arm(p, s, bench::paper_x0(), ref.sample(0.0f));
  const RefSample r = ref.sample(t);
  Vec q(2), dq(2), qd(2), dqd(2), ddqd(2), sv(2);
  q << r.q_rad[0] + 1e-3f, r.q_rad[1] - 2e-3f;
  dq << r.dq_radps[0] + 1e-3f, r.dq_radps[1] + 1e-3f;
  qd << r.q_rad[0], r.q_rad[1];
  dqd << r.dq_radps[0], r.dq_radps[1];
  ddqd << r.ddq_radps2[0], r.ddq_radps2[1];
  for (auto _ : st) {
    benchmark::DoNotOptimize(q.data());
    Vec u = bench::eigen_law<Mat, Vec>(p, s, t, q, dq, qd, dqd, ddqd, sv);
    benchmark::DoNotOptimize(u.data());
  }
}
void BM_EigenLawDynamicTvsmc(benchmark::State& st) { eigen_law_at<Eigen::MatrixXf, Eigen::VectorXf>(st, 3.0f); }
void BM_EigenLawDynamicNtsmc(benchmark::State& st) { eigen_law_at<Eigen::MatrixXf, Eigen::VectorXf>(st, 7.0f); }
void BM_EigenLawFixedTvsmc(benchmark::State& st) { eigen_law_at<Eigen::Matrix2f, Eigen::Vector2f>(st, 3.0f); }
void BM_EigenLawFixedNtsmc(benchmark::State& st) { eigen_law_at<Eigen::Matrix2f, Eigen::Vector2f>(st, 7.0f); }
BENCHMARK(BM_EigenLawDynamicTvsmc);
BENCHMARK(BM_EigenLawDynamicNtsmc);
BENCHMARK(BM_EigenLawFixedTvsmc);
BENCHMARK(BM_EigenLawFixedNtsmc);

#ifdef FTSMC_HAVE_KDL
// KDL's model evaluation on the same state: JntToMass + JntToCoriolis +
// JntToGravity (recursive Newton-Euler, double) and an Eigen LU solve of
// M x = u - C dq - G (what the law needs of M^-1).
void BM_KdlModelAndSolve(benchmark::State& st) {
  bench::KdlArm arm(kPaperNominalModel);
  Eigen::Vector2d u(1.0, 2.0);
  double q1 = 0.3, q2 = 0.7;
  for (auto _ : st) {
    benchmark::DoNotOptimize(q1);
    arm.eval(q1, q2, 0.1, -0.2);
    const Eigen::Vector2d b = u - arm.cdq.data - arm.g.data;
    Eigen::Vector2d x = arm.M.data.partialPivLu().solve(b);
    benchmark::DoNotOptimize(x.data());
  }
}
BENCHMARK(BM_KdlModelAndSolve);

// KDL's three calls alone (no solve).
void BM_KdlModelTerms(benchmark::State& st) {
  bench::KdlArm arm(kPaperNominalModel);
  double q1 = 0.3;
  for (auto _ : st) {
    benchmark::DoNotOptimize(q1);
    arm.eval(q1, 0.7, 0.1, -0.2);
    benchmark::DoNotOptimize(arm.g.data.data());
  }
}
BENCHMARK(BM_KdlModelTerms);
#endif
#endif

void BM_ClosedLoopOneSecond(benchmark::State& st) {
  sim::Config c;
  c.law.v = 19.5f;
  c.duration_s = 1.0;
  for (auto _ : st) benchmark::DoNotOptimize(sim::run(c, {}));
}

// The rig's per-cycle costs outside the law: the drive sim's plant over one
// 1 ms period (10 RK4 sub-steps = 40 evaluations of M, C, G) and one CSV row
// of the trajectory log (13 floats printed to round-trip).
void BM_PlantPeriod(benchmark::State& st) {
  plant::TwoLinkPlant pl(plant::TwoLinkPlant::Params::from(kPaperTrueModel),
                         plant::TwoLinkPlant::paper_initial_state());
  const plant::Vec2d u{1.0, -0.5};
  for (auto _ : st) {
    pl.step(1e-3, u);
    benchmark::DoNotOptimize(pl.state());
    if (pl.state().t_s > 5.0) pl.set_state(plant::TwoLinkPlant::paper_initial_state());
  }
}

void BM_CsvRow(benchmark::State& st) {
  const PaperReference ref;
  const RefSample r = ref.sample(3.0f);
  const law::Measurement m{r.q_rad + Vec2{1.2345e-3f, -2.2e-3f}, r.dq_radps + Vec2{3.1e-3f, 1e-3f}};
  std::string csv;
  csv.reserve(1 << 20);
  uint32_t k = 0;
  for (auto _ : st) {
    sim::append_csv_row(csv, static_cast<double>(k) * 1e-3, m, r, Vec2{12.345678f, -3.2109876f},
                        Vec2{1.5e-4f, -2.5e-5f}, law::Phase::kTvsmc);
    if (csv.size() > (1u << 20) - 512) csv.clear();
    ++k;
  }
  benchmark::DoNotOptimize(csv.data());
}

// The same row through snprintf("%.6f,%.9g x 12,%d"): how the CSV was
// written before (same text; append_csv_row now uses std::to_chars).
void BM_CsvRowSnprintf(benchmark::State& st) {
  const PaperReference ref;
  const RefSample r = ref.sample(3.0f);
  const float v[12] = {r.q_rad[0] + 1.2345e-3f, r.q_rad[1] - 2.2e-3f, r.dq_radps[0] + 3.1e-3f,
                       r.dq_radps[1] + 1e-3f,   r.q_rad[0],           r.q_rad[1],
                       r.dq_radps[0],           r.dq_radps[1],        12.345678f,
                       -3.2109876f,             1.5e-4f,              -2.5e-5f};
  std::string csv;
  csv.reserve(1 << 20);
  uint32_t k = 0;
  for (auto _ : st) {
    char row[512];
    std::snprintf(row, sizeof row, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d\n",
                  static_cast<double>(k) * 1e-3, double{v[0]}, double{v[1]}, double{v[2]}, double{v[3]},
                  double{v[4]}, double{v[5]}, double{v[6]}, double{v[7]}, double{v[8]}, double{v[9]},
                  double{v[10]}, double{v[11]}, 2);
    csv += row;
    if (csv.size() > (1u << 20) - 512) csv.clear();
    ++k;
  }
  benchmark::DoNotOptimize(csv.data());
}

BENCHMARK(BM_PlantPeriod);
BENCHMARK(BM_CsvRow);
BENCHMARK(BM_CsvRowSnprintf);
BENCHMARK(BM_StepTvsmcReaching);
BENCHMARK(BM_StepTvsmc);
BENCHMARK(BM_StepNtsmc);
BENCHMARK(BM_ReferenceSample);
BENCHMARK(BM_ModelTerms);
BENCHMARK(BM_Solve2);
BENCHMARK(BM_ClosedLoopOneSecond)->Unit(benchmark::kMillisecond);

}  // namespace

// Before timing anything: the comparators must do the same work as ours
// (tests/bench/comparators.hpp; the same checks are unit tests). A failed
// check prints why and exits 3 without timing. The figures go into the
// JSON context (benchmark --benchmark_out) for tests/bench/run-bench.
int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  bool ok = true;
  char buf[64];
#ifdef FTSMC_HAVE_EIGEN
#ifdef FTSMC_HAVE_KDL
  for (int which = 0; which < 2; ++which) {
    const TwoLinkParams& m = which == 0 ? kPaperTrueModel : kPaperNominalModel;
    const bench::Agreement a = bench::kdl_agreement(m, m);
    std::fprintf(stderr, "check: KDL vs ours over %d states: max relative M %.2g, C dq %.2g, G %.2g (bound 1e-5)\n",
                 a.states, a.M, a.Cdq, a.G);
    if (!a.kdl_ok || !(a.worst() <= 1e-5)) ok = false;
    std::snprintf(buf, sizeof buf, "%.3g", a.worst());
    benchmark::AddCustomContext(which == 0 ? "kdl_agreement_true_model" : "kdl_agreement_nominal_model", buf);
  }
  benchmark::AddCustomContext("kdl", "yes");
#else
  benchmark::AddCustomContext("kdl", "no");
#endif
  const law::Params p = bench::compare_params();
  const bench::LawAgreement ld = bench::eigen_law_agreement<Eigen::MatrixXf, Eigen::VectorXf>(p, 1000);
  const bench::LawAgreement lf = bench::eigen_law_agreement<Eigen::Matrix2f, Eigen::Vector2f>(p, 1000);
  for (const bench::LawAgreement* a : {&ld, &lf}) {
    std::fprintf(stderr, "check: Eigen law (%s) vs ours over %d states: max |du| %.3g N m (bound %.2g), |ds|/(1+|s|) %.3g (bound %.0e)\n",
                 a == &ld ? "MatrixXf" : "Matrix2f", a->states, a->du_Nm, bench::kLawTorqueTol_Nm,
                 a->ds_rel, bench::kLawSTolRel);
    if (!a->ours_ok || !(a->du_Nm <= bench::kLawTorqueTol_Nm) || !(a->ds_rel <= bench::kLawSTolRel)) ok = false;
  }
  std::snprintf(buf, sizeof buf, "%.3g", std::max(ld.du_Nm, lf.du_Nm));
  benchmark::AddCustomContext("eigen_law_max_du_Nm", buf);
#endif
  if (!ok) {
    std::fprintf(stderr, "ftsmc-bench: a baseline does not do the same work as ours: not timing\n");
    return 3;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
