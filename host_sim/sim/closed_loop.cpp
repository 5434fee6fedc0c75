#include "closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>

#include "drive_io.hpp"
#include "float_plant.hpp"
#include "ftsmc/canopen/pdo_map.hpp"

namespace ftsmc::sim {

namespace {

// What the controller receives at sample k.
law::Measurement sense(const Config& c, const plant::TwoLinkPlant::State& x) {
  law::Measurement m;
  for (int i = 0; i < 2; ++i) {
    if (c.float_plant && (c.wire || c.encoder_cpr > 0)) {
      // The float drive model's sampling (the MCU image's), on the float
      // state (exact in double, so the casts are exact too).
      WireUnits w = c.wire_units;
      if (!c.wire) w.encoder_cpr = c.encoder_cpr;
      const float q = static_cast<float>(x.q_rad[i]);
      const float dq = static_cast<float>(x.dq_radps[i]);
      m.q_rad[i] = canopen::position_rad(plant::encoder_counts_f(q, w), w);
      m.dq_radps[i] = c.wire ? canopen::velocity_radps(plant::velocity_raw_f(dq, w), w) : dq;
    } else if (c.wire) {
      // The drive's sampling (drive_io.hpp) and the controller's decoding
      // (the firmware codec, pdo_map.hpp): the bus minus the frames.
      m.q_rad[i] = canopen::position_rad(plant::encoder_counts(x.q_rad[i], c.wire_units), c.wire_units);
      m.dq_radps[i] =
          canopen::velocity_radps(plant::velocity_raw(x.dq_radps[i], c.wire_units), c.wire_units);
    } else if (c.encoder_cpr > 0) {
      WireUnits w;
      w.encoder_cpr = c.encoder_cpr;
      m.q_rad[i] = canopen::position_rad(plant::encoder_counts(x.q_rad[i], w), w);
      m.dq_radps[i] = static_cast<float>(x.dq_radps[i]);
    } else {
      m.q_rad[i] = static_cast<float>(x.q_rad[i]);
      m.dq_radps[i] = static_cast<float>(x.dq_radps[i]);
    }
  }
  return m;
}

// The torque the plant sees for a command: encoded by the controller's codec
// (int16 at the torque LSB, saturated) and decoded as the drive does.
plant::Vec2d actuate(const Config& c, const Vec2& u) {
  plant::Vec2d out{0.0, 0.0};
  for (int i = 0; i < 2; ++i) {
    if (c.wire) {
      int16_t raw = 0;
      canopen::torque_to_raw(u[i], c.wire_units, raw);  // non-finite -> 0, as on the bus
      out[i] = plant::torque_from_raw(raw, c.wire_units);
    } else {
      out[i] = static_cast<double>(u[i]);
    }
  }
  return out;
}

}  // namespace

Summary run(const Config& c, const std::function<void(const Sample&)>& on_sample) {
  Summary sum;
  plant::TwoLinkPlant plant(c.plant, c.x0);
  // --plant float: the same interval, in float (float_plant.hpp).
  const TwoLinkParams fp{static_cast<float>(c.plant.m1_kg), static_cast<float>(c.plant.m2_kg),
                         static_cast<float>(c.plant.l1_m), static_cast<float>(c.plant.l2_m),
                         static_cast<float>(c.plant.g_mps2)};
  const plant::FloatPlantState fx0{
      Vec2{static_cast<float>(c.x0.q_rad[0]), static_cast<float>(c.x0.q_rad[1])},
      Vec2{static_cast<float>(c.x0.dq_radps[0]), static_cast<float>(c.x0.dq_radps[1])}};
  plant::FloatPlant fplant(fp, c.plant.disturbance, c.plant.substeps,
                           static_cast<uint32_t>(std::llround(c.rate_hz)), fx0);
  // The controller's nominal model in double, only for the M0^-1 d diagnostic.
  plant::TwoLinkPlant nominal(plant::TwoLinkPlant::Params::from(c.law.nominal, false), c.x0);
  const PaperReference ref;
  law::State st;

  const double dt = 1.0 / c.rate_hz;
  const float dt_f = 1.0f / static_cast<float>(c.rate_hz);
  const uint32_t n_samples = static_cast<uint32_t>(std::llround(c.duration_s * c.rate_hz)) + 1;
  const double T = static_cast<double>(c.law.T_s);
  std::deque<Vec2> pending;  // commands not yet applied (the delay line)
  TrackingStats tracking(c.law, c.rate_hz);
  uint32_t n_samples_run = n_samples;

  for (uint32_t k = 0; k < n_samples; ++k) {
    const double t = static_cast<double>(k) * dt;
    plant::TwoLinkPlant::State x = plant.state();
    if (c.float_plant) {
      const plant::FloatPlantState& xf = fplant.state();
      for (int i = 0; i < 2; ++i) {
        x.q_rad[i] = static_cast<double>(xf.q_rad[i]);
        x.dq_radps[i] = static_cast<double>(xf.dq_radps[i]);
      }
      x.t_s = t;
    }
    const float t_f = static_cast<float>(k) * dt_f;
    const law::Measurement y = sense(c, x);
    const RefSample r = ref.sample(t_f);
    if (k == 0) {
      const law::Fault f = law::arm(c.law, st, y, r);
      if (f != law::Fault::kNone && sum.first_fault == law::Fault::kNone) {
        sum.first_fault = f;
        sum.first_fault_sample = 0;
      }
    }
    const law::Command cmd = law::step(c.law, st, t_f, y, r);
    if (cmd.fault != law::Fault::kNone && sum.first_fault == law::Fault::kNone) {
      sum.first_fault = cmd.fault;
      sum.first_fault_sample = k;
    }
    pending.push_back(cmd.torque_Nm);
    Vec2 u_applied;  // zero until the delay line fills
    if (pending.size() > c.delay_samples) {
      u_applied = pending.front();
      pending.pop_front();
    }
    const plant::Vec2d u_plant = actuate(c, u_applied);

    // M0^-1 d = qdd - M0^-1 (u - C0 dq - G0), with qdd the true acceleration.
    const plant::Vec2d qdd = plant.acceleration(x.t_s, x.q_rad, x.dq_radps, u_plant);
    const plant::TwoLinkPlant::Terms n0 = nominal.terms(x.q_rad, x.dq_radps);
    const double r0 = u_plant[0] - n0.Cdq[0] - n0.G[0];
    const double r1 = u_plant[1] - n0.Cdq[1] - n0.G[1];
    const double det = n0.M11 * n0.M22 - n0.M12 * n0.M12;
    const plant::Vec2d minv_d{qdd[0] - (n0.M22 * r0 - n0.M12 * r1) / det,
                              qdd[1] - (n0.M11 * r1 - n0.M12 * r0) / det};

    Sample smp{t, x.q_rad, x.dq_radps, y, r.q_rad, r.dq_radps, cmd.torque_Nm, u_applied,
               cmd.s, cmd.phase, cmd.fault, minv_d};
    if (on_sample) on_sample(smp);

    // Summary figures, on the true plant state.
    double e[2], de[2];
    for (int i = 0; i < 2; ++i) {
      e[i] = x.q_rad[i] - static_cast<double>(r.q_rad[i]);
      de[i] = x.dq_radps[i] - static_cast<double>(r.dq_radps[i]);
      sum.max_minv_d[i] = std::max(sum.max_minv_d[i], std::fabs(minv_d[i]));
      if (t > T) sum.max_minv_d_after_T[i] = std::max(sum.max_minv_d_after_T[i], std::fabs(minv_d[i]));
    }
    tracking.add(k, t, e, de, cmd.torque_Nm, cmd.s, cmd.phase);

    if (k + 1 < n_samples) {
      if (!c.float_plant) {
        plant.step(dt, u_plant);
      } else if (!fplant.step(Vec2{static_cast<float>(u_plant[0]), static_cast<float>(u_plant[1])})) {
        sum.plant_ok = false;  // float(u_plant) is exact: u_plant holds float values
        n_samples_run = k + 1;
        break;
      }
    }
  }
  static_cast<Tracking&>(sum) = tracking.result();
  sum.samples = n_samples_run;
  sum.sliding_bound_ok =
      static_cast<double>(c.law.v) > std::max(sum.max_minv_d[0], sum.max_minv_d[1]);
  return sum;
}

VPick pick_v(const Config& c, double margin, int max_iter) {
  VPick r;
  Config k = c;
  for (r.runs = 1; r.runs <= max_iter; ++r.runs) {
    const Summary s = run(k, {});
    r.v = k.law.v;
    r.max_minv_d = std::max(s.max_minv_d[0], s.max_minv_d[1]);
    if (s.first_fault == law::Fault::kNone &&
        static_cast<double>(k.law.v) >= margin * r.max_minv_d) {
      r.ok = true;
      return r;
    }
    // Round up to 0.5 so that the result is a number a person would write.
    const double next = std::ceil(2.0 * margin * r.max_minv_d) / 2.0;
    k.law.v = static_cast<float>(std::max(next, static_cast<double>(k.law.v) + 0.5));
  }
  r.runs = max_iter;
  return r;
}

std::string summary_json(const Config& c, const Summary& s) {
  char buf[4096];
  const auto& p = c.law;
  std::snprintf(
      buf, sizeof buf,
      "{\n"
      "  \"params\": {\"n\": %.9g, \"T\": %.9g, \"tf\": %.9g, \"beta_p1\": %d, \"beta_p2\": %d, "
      "\"K\": %.9g, \"eps\": %.9g, \"v\": %.9g, \"tau_min\": %.9g, \"layer_dt\": %.9g, "
      "\"ntsmc_layer\": \"%s\"},\n"
      "  \"rate_hz\": %.9g, \"delay_samples\": %u, \"duration_s\": %.9g, \"wire\": %s, "
      "\"encoder_cpr\": %u,\n"
      "  \"samples\": %u,\n"
      "%s"
      "  \"max_minv_d\": [%.9e, %.9e],\n"
      "  \"max_minv_d_after_T\": [%.9e, %.9e],\n"
      "  \"sliding_bound_ok\": %s,\n"
      "  \"fault\": \"%s\",\n"
      "  \"first_fault_sample\": %u\n"
      "}\n",
      static_cast<double>(p.n), static_cast<double>(p.T_s), static_cast<double>(p.tf_s),
      p.beta_p1, p.beta_p2, static_cast<double>(p.K), static_cast<double>(p.eps),
      static_cast<double>(p.v), static_cast<double>(p.tau_min_s),
      static_cast<double>(p.layer_dt_s),
      p.ntsmc_layer == law::NtsmcLayer::kScaledByOneOverN ? "bumpless" : "paper", c.rate_hz, c.delay_samples,
      c.duration_s, c.wire ? "true" : "false", c.encoder_cpr, s.samples,
      tracking_json(s).c_str(), s.max_minv_d[0], s.max_minv_d[1], s.max_minv_d_after_T[0],
      s.max_minv_d_after_T[1], s.sliding_bound_ok ? "true" : "false",
      law::to_string(s.first_fault), s.first_fault_sample);
  return buf;
}

}  // namespace ftsmc::sim
