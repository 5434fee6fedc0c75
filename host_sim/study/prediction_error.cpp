#include "prediction_error.hpp"

#include <algorithm>
#include <cmath>

#include "ftsmc/reference.hpp"

namespace ftsmc::study {

const double kPredictionBinEdges_Nm[6] = {2.0, 5.0, 10.0, 20.0, 50.0, 1e300};

namespace {
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t i = static_cast<size_t>(std::floor(q * static_cast<double>(v.size() - 1) + 0.5));
  return v[i];
}
}  // namespace

std::vector<PredictionBin> prediction_error(const sim::Config& c) {
  const law::Params p = sim::loop_law(c);
  const double h = 1.0 / c.rate_hz;
  const plant::TwoLinkPlant tru(c.plant, c.x0);
  plant::TwoLinkPlant::Params np = plant::TwoLinkPlant::Params::from(p.nominal, false);
  np.friction_Nms = 0.0;
  const plant::TwoLinkPlant nom(np, c.x0);
  // A State with the nominal constants latched; its history is set per sample.
  law::State st;
  const PaperReference ref;
  bool armed = false;
  bool have_prev = false;
  Vec2 pred_dq{};
  Vec2 u_prev{};  // the command of the previous sample: what acts over [t_k, t_k+1]
  double m_prev = 0.0, u_abs_prev = 0.0;
  plant::Vec2d m_signed{0.0, 0.0}, at_prev{0.0, 0.0}, ua_prev{0.0, 0.0};
  const size_t nb = sizeof kPredictionBinEdges_Nm / sizeof kPredictionBinEdges_Nm[0];
  std::vector<std::vector<double>> err(nb), model(nb);
  std::vector<double> max_res(nb, 0.0);
  std::vector<uint64_t> over(nb, 0);
  sim::run(c, [&](const sim::Sample& x) {
    if (have_prev) {
      const double e = std::max(std::fabs(static_cast<double>(pred_dq[0]) - x.dq_radps[0]),
                                std::fabs(static_cast<double>(pred_dq[1]) - x.dq_radps[1]));
      size_t b = 0;
      while (b + 1 < nb && u_abs_prev >= kPredictionBinEdges_Nm[b]) ++b;
      err[b].push_back(e);
      model[b].push_back(m_prev);
      // The true acceleration at t_k+1 with the same torque: its change over
      // the period bounds the remainder.
      const plant::Vec2d an = tru.acceleration(x.t_s, x.q_rad, x.dq_radps, ua_prev);
      double r = 0.0, bound = 0.0;
      for (int j = 0; j < 2; ++j) {
        r = std::max(r, std::fabs(static_cast<double>(pred_dq[j]) - x.dq_radps[j] - m_signed[j]));
        const double J = 1.5 * std::fabs(an[j] - at_prev[j]) / h;
        bound = std::max(bound, J * h * h / 2 + 4 * 1.2e-7 * std::max(1.0, std::fabs(x.dq_radps[j])));
      }
      max_res[b] = std::max(max_res[b], r);
      if (r > bound) ++over[b];
    }
    have_prev = false;
    if (x.fault != law::Fault::kNone) return;
    if (!armed) {
      if (law::arm(p, st, x.y, ref.sample(0.0f)) != law::Fault::kNone) return;
      armed = true;
    }
    st.u_hist_Nm[law::kMaxDelayPeriods - 1] = u_prev;
    const law::Measurement xp = law::predict(p, st, x.y);
    pred_dq = xp.dq_radps;
    // u: the command the law's history holds (the plant receives it in wire
    // units and saturated, when the loop has them).
    const plant::Vec2d ud{static_cast<double>(u_prev[0]), static_cast<double>(u_prev[1])};
    const plant::Vec2d& ua = ud;
    const plant::Vec2d z{0.0, 0.0};
    const plant::Vec2d at = tru.acceleration(x.t_s, x.q_rad, x.dq_radps, ua);
    const plant::Vec2d a0 = tru.acceleration(x.t_s, x.q_rad, x.dq_radps, z);
    const plant::Vec2d nt = nom.acceleration(x.t_s, x.q_rad, x.dq_radps, ud);
    const plant::Vec2d n0 = nom.acceleration(x.t_s, x.q_rad, x.dq_radps, z);
    for (int j = 0; j < 2; ++j) m_signed[j] = h * ((nt[j] - n0[j]) - (at[j] - a0[j]));
    m_prev = std::max(std::fabs(m_signed[0]), std::fabs(m_signed[1]));
    u_abs_prev = std::max(std::fabs(ud[0]), std::fabs(ud[1]));
    at_prev = at;
    ua_prev = ua;
    u_prev = x.u_cmd_Nm;
    have_prev = true;
  });
  std::vector<PredictionBin> out;
  double lo = 0.0;
  for (size_t b = 0; b < nb; ++b) {
    PredictionBin r;
    r.u_lo_Nm = lo;
    r.u_hi_Nm = kPredictionBinEdges_Nm[b];
    r.n = err[b].size();
    r.median_err_radps = quantile(err[b], 0.5);
    r.p95_err_radps = quantile(err[b], 0.95);
    r.median_model_radps = quantile(model[b], 0.5);
    r.max_residual_radps = max_res[b];
    r.residual_over_bound = over[b];
    out.push_back(r);
    lo = kPredictionBinEdges_Nm[b];
  }
  return out;
}

}  // namespace ftsmc::study
