#include "closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>

#include "drive_io.hpp"
#include "float_plant.hpp"
#include "ftsmc/canopen/pdo_map.hpp"
#include "ftsmc/task/controller_od.hpp"
#include "ftsmc/task/cycle.hpp"
#include "ftsmc/task/service_step.hpp"
#include "cli.hpp"
#include "rng.hpp"

namespace ftsmc::sim {

namespace {

// What the controller receives at sample k. Noise (if any) is added to the
// true values first, then quantized as the sensor/bus would.
law::Measurement sense(const Config& c, plant::TwoLinkPlant::State x, Rng* noise) {
  if (noise) {
    for (int i = 0; i < 2; ++i) {
      x.q_rad[i] += c.noise_q_rad * noise->normal();
      x.dq_radps[i] += c.noise_dq_radps * noise->normal();
    }
  }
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
    if (c.torque_limit_Nm > 0.0) out[i] = std::clamp(out[i], -c.torque_limit_Nm, c.torque_limit_Nm);
  }
  return out;
}

}  // namespace

namespace {
// One nominal model and one set of input limits for every controller: the
// law's (a fair comparison).
template <class P>
P with_law_model(P p, const Config& c) {
  p.nominal = c.law.nominal;
  p.limits.max_abs_error_rad = c.law.max_abs_error_rad;
  p.limits.max_abs_velocity_radps = c.law.max_abs_velocity_radps;
  return p;
}
}  // namespace

law::Params loop_law(const Config& c) {
  law::Params p = c.law;
  if (p.delay_periods > 0) p.period_s = 1.0f / static_cast<float>(c.rate_hz);
  return p;
}

baselines::CtcPdParams ctc_params(const Config& c) { return with_law_model(c.ctc, c); }

baselines::BlSmcParams bl_params(const Config& c) { return with_law_model(c.bl, c); }

baselines::NtsmcParams ntsmc_params(const Config& c) {
  baselines::NtsmcParams p;
  p.beta_p1 = c.law.beta_p1;
  p.beta_p2 = c.law.beta_p2;
  p.K = c.law.K;
  p.eps = c.law.eps;
  p.v = c.law.v;
  return with_law_model(p, c);
}

double switching_gain(const Config& c) {
  switch (c.controller) {
    case baselines::Kind::kFtsmc:
    case baselines::Kind::kNtsmc: return static_cast<double>(c.law.v);
    case baselines::Kind::kBlSmc: return static_cast<double>(c.bl.k_radps2);
    case baselines::Kind::kCtcPd: return 0.0;
  }
  return 0.0;
}

std::string validate_controller(const Config& c, std::string& flag) {
  flag.clear();
  // The law's parameters carry the shared nominal model and limits (and
  // NTSMC's gains): they must be valid whichever controller runs.
  const law::ParamStatus st = law::validate(loop_law(c));
  if (st != law::ParamStatus::kOk) {
    flag = cli::flag_for(st);
    return law::to_string(st);
  }
  baselines::ParamStatus b = baselines::ParamStatus::kOk;
  switch (c.controller) {
    case baselines::Kind::kFtsmc: break;
    case baselines::Kind::kCtcPd:
      b = baselines::validate(ctc_params(c));
      flag = b == baselines::ParamStatus::kZetaNotPositive ? "--ctc-zeta" : "--ctc-wn";
      break;
    case baselines::Kind::kBlSmc:
      b = baselines::validate(bl_params(c));
      flag = b == baselines::ParamStatus::kKNotPositive     ? "--bl-k"
             : b == baselines::ParamStatus::kPhiNotPositive ? "--bl-phi"
                                                            : "--bl-lambda";
      break;
    case baselines::Kind::kNtsmc: b = baselines::validate(ntsmc_params(c)); flag = "--law ntsmc"; break;
  }
  if (b != baselines::ParamStatus::kOk) return baselines::to_string(b);
  flag.clear();
  return "";
}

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
  // The paper's law runs in the firmware's cycle (task/cycle.hpp), the one
  // the controller runs on the bus. Its limits are open: the plausibility
  // checks a transport, and this loop has none (the law still checks the
  // speed and error limits itself); the torque limit is the drives' clamp
  // below (actuate), after the wire, as on the bus.
  // The law with the loop's period (the delay compensation's); Cycle keeps a
  // reference to it.
  const law::Params lp = loop_law(c);
  task::Cycle cycle(lp);
  {
    task::CycleLimits lim;
    lim.feedback.max_abs_velocity_radps = std::numeric_limits<float>::max();
    lim.feedback.dt_s = 1.0f / static_cast<float>(c.rate_hz);
    lim.torque_limit_Nm = std::numeric_limits<float>::max();
    cycle.reset(lim);
  }
  task::CycleInput cin;
  task::CycleOutput cout;

  // Service mode: the controller's configuration and service state, as the
  // control task holds them (ControlTask::start, Running::begin_running).
  ControlConfig ccfg;
  ccfg.law = lp;
  ccfg.motion_limits = c.motion_limits;
  ccfg.rate_hz = static_cast<uint32_t>(std::llround(c.rate_hz));
  ccfg.service = true;
  if (c.script != nullptr) {
    // The controller's output guard (ControlConfig::torque_limit_Nm, its
    // --torque-limit) before the wire, as the task's set_limits(); this
    // loop's --torque-limit stays the plant's clamp.
    task::CycleLimits lim = cycle.limits();
    lim.torque_limit_Nm = ccfg.torque_limit_Nm;
    cycle.reset(lim);
  }
  task::Service svc;
  svc.params = motion_params(ccfg);
  svc.stepping = true;
  task::ServiceObjects svc_ctx{&svc};
  size_t next_command = 0;
  int answer_for = -1;  // the outcome a waiting 0x2000:1 answer belongs to
  // One SDO download as the task's server takes it: a new request drops a
  // waiting answer (Running::on_sdo_request).
  const auto download = [&](uint16_t index, uint8_t sub, uint32_t raw) {
    svc.answer_queued = false;
    svc.answer_checking = false;
    answer_for = -1;
    const auto* e = task::od::kDictionary.find(index, sub);
    const uint8_t size = e == nullptr ? uint8_t{4} : canopen::od::size_of(e->type);
    return canopen::od::download(task::od::kDictionary, svc_ctx, ccfg, index, sub, raw, size);
  };
  // The script's commands of cycle k, before its step.
  const auto apply_commands = [&](uint32_t k) {
    while (c.script != nullptr && next_command < c.script->commands.size() &&
           c.script->commands[next_command].k == k) {
      const ScriptCommand& sc = c.script->commands[next_command++];
      CommandOutcome oc;
      oc.line = sc.line;
      oc.k = k;
      oc.text = format_command(sc);
      uint32_t abort = 0;
      uint16_t controlword = 0;
      switch (sc.op) {
        case ScriptOp::kMove: controlword = static_cast<uint16_t>(motion::Command::kMove); break;
        case ScriptOp::kHold: controlword = static_cast<uint16_t>(motion::Command::kHold); break;
        case ScriptOp::kStop: controlword = static_cast<uint16_t>(motion::Command::kStop); break;
        case ScriptOp::kFaultReset: controlword = static_cast<uint16_t>(motion::Command::kFaultReset); break;
        case ScriptOp::kSet: abort = download(sc.index, sc.sub, sc.raw); break;
        case ScriptOp::kEnd: break;
      }
      if (sc.op == ScriptOp::kMove) {
        for (int i = 0; i < 3 && abort == 0; ++i) {
          const float arg = i < 2 ? sc.q_rad[i] : sc.D_s;
          abort = download(task::od::kMotionCommandIndex, static_cast<uint8_t>(2 + i), task::od::bits_of(arg));
        }
      }
      if (controlword != 0 && abort == 0) {
        abort = download(task::od::kMotionCommandIndex, task::od::kMotionControlwordSub, controlword);
      }
      if (abort == task::kSdoAnswerDeferred) {
        answer_for = static_cast<int>(sum.outcomes.size());  // the step decides
      } else {
        oc.answered = true;
        oc.k_answer = k;
        oc.abort = abort;
      }
      sum.outcomes.push_back(oc);
    }
  };

  const double dt = 1.0 / c.rate_hz;
  const float dt_f = 1.0f / static_cast<float>(c.rate_hz);
  const uint32_t n_samples =
      c.samples > 0 ? c.samples : static_cast<uint32_t>(std::llround(c.duration_s * c.rate_hz)) + 1;
  const double T = static_cast<double>(c.law.T_s);
  std::deque<Vec2> pending;  // commands not yet applied (the delay line)
  TrackingStats tracking(c.law, c.rate_hz);
  uint32_t n_samples_run = n_samples;
  const bool noisy = c.noise_q_rad > 0.0 || c.noise_dq_radps > 0.0;
  Rng noise_rng(c.noise_seed);
  const baselines::CtcPdParams ctc = ctc_params(c);
  const baselines::BlSmcParams bl = bl_params(c);
  const baselines::NtsmcParams nt = ntsmc_params(c);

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
    const law::Measurement y = sense(c, x, noisy ? &noise_rng : nullptr);
    RefSample r = ref.sample(t_f);
    law::Command cmd;
    task::ServiceStepResult service = task::ServiceStepResult::kStepped;
    switch (c.controller) {
      case baselines::Kind::kFtsmc:
        cin.k = k;
        cin.t_s = t_f;
        cin.m = y;
        if (c.script == nullptr) {
          cycle.step(cin, ref, cout);
        } else {
          apply_commands(k);
          service = task::service_step(cycle, svc, cin, cout);
          uint32_t abort = 0;
          if (service != task::ServiceStepResult::kChecksFailed &&
              task::command_answer(svc.command_applied, svc.out, svc.answer_queued, svc.answer_checking, abort) &&
              answer_for >= 0) {
            CommandOutcome& oc = sum.outcomes[static_cast<size_t>(answer_for)];
            oc.answered = true;
            oc.k_answer = k;
            oc.abort = abort;
            answer_for = -1;
          }
          if (service == task::ServiceStepResult::kQuickStop) {
            // The controller ends the run in this cycle, before its row.
            sum.stopped = true;
            n_samples_run = k;
            break;
          }
          r = cout.ref;
        }
        cmd = cout.cmd;
        // Service mode: the guarded torques, which the controller sends.
        if (c.script != nullptr && cout.fault == TaskFault::kNone) cmd.torque_Nm = cout.torque_Nm;
        if (cout.fault == TaskFault::kImplausibleFeedback) {
          // With open limits only a non-finite value is implausible: the
          // command the law gives for it.
          cmd = law::Command{};
          cmd.fault = law::Fault::kNonFiniteMeasurement;
          cmd.phase = law::phase_at(c.law, t_f);
        }
        if (cout.fault != TaskFault::kNone && sum.first_fault == law::Fault::kNone) {
          // The arming's fault on the first cycle, else the step's.
          sum.first_fault = cout.fault == TaskFault::kLawFault ? static_cast<law::Fault>(cout.detail)
                                                               : cmd.fault;
          sum.first_fault_sample = k;
        }
        break;
      case baselines::Kind::kCtcPd: cmd = baselines::step(ctc, y, r); break;
      case baselines::Kind::kBlSmc: cmd = baselines::step(bl, y, r); break;
      case baselines::Kind::kNtsmc: cmd = baselines::step(nt, y, r); break;
    }
    if (sum.stopped) break;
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
    if (c.script != nullptr) {
      smp.motion_state = svc.out.state;
      smp.time_to_tf_s = svc.out.time_to_tf_s;
      smp.command = svc.command_applied ? svc.command.controlword : uint16_t{0};
      smp.refusal = svc.out.refusal;
      smp.move_refusal = svc.out.move_refusal;
    }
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
  sum.sliding_bound_ok = switching_gain(c) > std::max(sum.max_minv_d[0], sum.max_minv_d[1]);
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

namespace {
// The controller line of the summary; empty for the paper's law so that its
// summary is byte-for-byte what it was (the HIL rig compares summaries).
std::string controller_json(const Config& c) {
  char buf[512];
  switch (c.controller) {
    case baselines::Kind::kFtsmc: return "";
    case baselines::Kind::kCtcPd:
      std::snprintf(buf, sizeof buf, "  \"law\": \"ctc-pd\", \"ctc\": {\"wn\": %.9g, \"zeta\": %.9g},\n",
                    static_cast<double>(c.ctc.wn_radps), static_cast<double>(c.ctc.zeta));
      return buf;
    case baselines::Kind::kBlSmc:
      std::snprintf(buf, sizeof buf,
                    "  \"law\": \"bl-smc\", \"bl\": {\"lambda\": %.9g, \"k\": %.9g, \"phi\": %.9g},\n",
                    static_cast<double>(c.bl.lambda_radps), static_cast<double>(c.bl.k_radps2),
                    static_cast<double>(c.bl.phi_radps));
      return buf;
    case baselines::Kind::kNtsmc:
      return "  \"law\": \"ntsmc\", \"ntsmc\": \"K, beta, eps, v of params, from t = 0\",\n";
  }
  return "";
}
}  // namespace

std::string summary_json(const Config& c, const Summary& s) {
  char buf[4096];
  const auto& p = c.law;
  // The NTSMC layer and the delay compensation only when set, so that the
  // summaries of the law without them keep their bytes.
  char extra[96] = "";
  if (p.ntsmc_eps > 0.0f || p.delay_periods > 0) {
    std::snprintf(extra, sizeof extra, ", \"ntsmc_eps\": %.9g, \"delay_comp\": %d",
                  static_cast<double>(p.ntsmc_eps), p.delay_periods);
  }
  std::snprintf(
      buf, sizeof buf,
      "{\n"
      "  \"params\": {\"n\": %.9g, \"T\": %.9g, \"tf\": %.9g, \"beta_p1\": %d, \"beta_p2\": %d, "
      "\"K\": %.9g, \"eps\": %.9g, \"v\": %.9g, \"tau_min\": %.9g, \"layer_dt\": %.9g, "
      "\"ntsmc_layer\": \"%s\"%s},\n"
      "  \"rate_hz\": %.9g, \"delay_samples\": %u, \"duration_s\": %.9g, \"wire\": %s, "
      "\"encoder_cpr\": %u,\n"
      "  \"samples\": %u,\n"
      "%s"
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
      p.ntsmc_layer == law::NtsmcLayer::kScaledByOneOverN ? "bumpless" : "paper", extra, c.rate_hz, c.delay_samples,
      c.duration_s, c.wire ? "true" : "false", c.encoder_cpr, s.samples,
      controller_json(c).c_str(), tracking_json(s).c_str(), s.max_minv_d[0], s.max_minv_d[1], s.max_minv_d_after_T[0],
      s.max_minv_d_after_T[1], s.sliding_bound_ok ? "true" : "false",
      law::to_string(s.first_fault), s.first_fault_sample);
  return buf;
}

}  // namespace ftsmc::sim
