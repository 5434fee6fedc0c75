// Speed of the control step per phase and of its parts, on the host.
// Not a test: figures to compare within one run (tests/bench/run-bench
// prints ratios). The cycle counts on the MCU are in toolchain/bench-insns.sh.
#include <benchmark/benchmark.h>

#include "closed_loop.hpp"
#include "ftsmc/law.hpp"
#ifdef FTSMC_HAVE_EIGEN
#include <Eigen/Dense>
#endif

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
#endif

void BM_ClosedLoopOneSecond(benchmark::State& st) {
  sim::Config c;
  c.law.v = 19.5f;
  c.duration_s = 1.0;
  for (auto _ : st) benchmark::DoNotOptimize(sim::run(c, {}));
}

BENCHMARK(BM_StepTvsmcReaching);
BENCHMARK(BM_StepTvsmc);
BENCHMARK(BM_StepNtsmc);
BENCHMARK(BM_ReferenceSample);
BENCHMARK(BM_ModelTerms);
BENCHMARK(BM_Solve2);
BENCHMARK(BM_ClosedLoopOneSecond)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
