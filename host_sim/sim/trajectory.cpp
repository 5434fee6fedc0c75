#include "trajectory.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace ftsmc::sim {

void append_csv_row(std::string& csv, double t_s, const law::Measurement& y, const RefSample& r,
                    const Vec2& u_Nm, const Vec2& s, law::Phase phase) {
  // The text of "%.6f,%.9g x 12,%d\n", through std::to_chars (the standard
  // defines to_chars with a precision as printf's output), several times
  // faster than snprintf per row; the row is most of the controller's user
  // time in the emulated rig (docs/benchmarks.md).
  char row[512];
  char* p = row;
  char* const end = row + sizeof row;
  p = std::to_chars(p, end, t_s, std::chars_format::fixed, 6).ptr;
  const float v[12] = {y.q_rad[0],     y.q_rad[1],     y.dq_radps[0],   y.dq_radps[1],
                       r.q_rad[0],     r.q_rad[1],     r.dq_radps[0],   r.dq_radps[1],
                       u_Nm[0],        u_Nm[1],        s[0],            s[1]};
  for (float x : v) {
    *p++ = ',';
    p = std::to_chars(p, end, x, std::chars_format::general, 9).ptr;
  }
  *p++ = ',';
  p = std::to_chars(p, end, static_cast<int>(phase)).ptr;
  *p++ = '\n';
  csv.append(row, static_cast<size_t>(p - row));
}

void append_service_csv_row(std::string& csv, double t_s, const law::Measurement& y, const RefSample& r,
                            const Vec2& u_Nm, const Vec2& s, law::Phase phase, const ServiceColumns& m) {
  append_csv_row(csv, t_s, y, r, u_Nm, s, phase);
  csv.pop_back();  // the row's newline: the service columns follow
  char row[96];
  const int n = std::snprintf(row, sizeof row, ",%d,%.9g,%d,%d,%d\n", m.state, static_cast<double>(m.time_to_tf_s),
                              m.command, m.refusal, m.move_refusal);
  csv.append(row, static_cast<size_t>(n));
}

TrackingStats::TrackingStats(const law::Params& p, double rate_hz)
    : k_tf_(static_cast<uint32_t>(std::llround(static_cast<double>(p.tf_s) * rate_hz))),
      tf_s_(static_cast<double>(p.tf_s)),
      layer_(10.0 * static_cast<double>(p.eps)) {}

void TrackingStats::add(uint32_t k, double t_s, const double (&e)[2], const double (&de)[2],
                        const Vec2& u_Nm, const Vec2& s, law::Phase phase) {
  ++n_;
  for (int i = 0; i < 2; ++i) {
    t_.max_abs_u = std::max(t_.max_abs_u, std::fabs(static_cast<double>(u_Nm[i])));
    t_.max_abs_s[i] = std::max(t_.max_abs_s[i], std::fabs(static_cast<double>(s[i])));
  }
  if (std::fabs(static_cast<double>(s[0])) <= layer_ &&
      std::fabs(static_cast<double>(s[1])) <= layer_) {
    ++n_in_layer_;
  }
  if (k == k_tf_) {
    for (int i = 0; i < 2; ++i) {
      t_.e_tf[i] = e[i];
      t_.de_tf[i] = de[i];
    }
  }
  if (t_s > tf_s_) {
    t_.max_abs_e_after_tf = std::max(t_.max_abs_e_after_tf, std::max(std::fabs(e[0]), std::fabs(e[1])));
    t_.max_abs_de_after_tf =
        std::max(t_.max_abs_de_after_tf, std::max(std::fabs(de[0]), std::fabs(de[1])));
    sum_e2_ += e[0] * e[0] + e[1] * e[1];
    ++n_after_;
  }
  // Torque continuity: consecutive commands.
  if (have_prev_) {
    const double du = std::max(std::fabs(static_cast<double>(u_Nm[0] - u_prev_[0])),
                               std::fabs(static_cast<double>(u_Nm[1] - u_prev_[1])));
    if (prev_phase_ != law::Phase::kNtsmc && phase == law::Phase::kNtsmc) {
      t_.u_jump_at_tf = du;
    } else if (t_s > 0.1) {
      t_.max_du_elsewhere = std::max(t_.max_du_elsewhere, du);
    }
  }
  u_prev_ = u_Nm;
  prev_phase_ = phase;
  have_prev_ = true;
}

Tracking TrackingStats::result() const {
  Tracking t = t_;
  t.rms_e_after_tf = n_after_ ? std::sqrt(sum_e2_ / (2.0 * n_after_)) : 0.0;
  t.frac_in_boundary_layer = n_ ? static_cast<double>(n_in_layer_) / n_ : 0.0;
  return t;
}

std::string tracking_json(const Tracking& t) {
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "  \"e_tf\": [%.9e, %.9e],\n"
                "  \"de_tf\": [%.9e, %.9e],\n"
                "  \"max_abs_e_after_tf\": %.9e,\n"
                "  \"max_abs_de_after_tf\": %.9e,\n"
                "  \"rms_e_after_tf\": %.9e,\n"
                "  \"max_abs_u\": %.9e,\n"
                "  \"u_jump_at_tf\": %.9e,\n"
                "  \"max_du_elsewhere\": %.9e,\n"
                "  \"max_abs_s\": [%.9e, %.9e],\n"
                "  \"frac_in_boundary_layer\": %.6f,\n",
                t.e_tf[0], t.e_tf[1], t.de_tf[0], t.de_tf[1], t.max_abs_e_after_tf,
                t.max_abs_de_after_tf, t.rms_e_after_tf, t.max_abs_u, t.u_jump_at_tf,
                t.max_du_elsewhere, t.max_abs_s[0], t.max_abs_s[1], t.frac_in_boundary_layer);
  return buf;
}

}  // namespace ftsmc::sim
