// ftsmc-controller: ftsmc::ControlTask over SocketCAN. Flags as ftsmc-sim's
// (law, rate, duration, CSV, summary JSON) plus the bus. See docs/hil.md.
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>

#include <algorithm>
#include <cstdarg>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "cli.hpp"
#include "script.hpp"
#include "trajectory.hpp"
#include "ftsmc/canopen/bus_load.hpp"
#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/control_task.hpp"
#include "ftsmc/hal/posix/file_slots.hpp"
#include "ftsmc/hal/socketcan_port.hpp"
#include "ftsmc/hal/storage.hpp"
#include "ftsmc/motion/config.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// The defaults in brackets are ControlConfig's, printed from it.
const char* kUsage =
    "usage: ftsmc-controller [options]\n"
    "  --iface NAME            CAN interface [$FTSMC_CAN_IFACE or vcan0]\n"
    "  --nodes A,B             drive node ids of joint 1 and 2 [%u,%u]\n"
    "  --rate-hz R             control rate (integer Hz, 1..10000) [%u]\n"
    "  --duration S            run time; cycles = round(S * R) + 1 like ftsmc-sim [10]\n"
    "  --lockstep              SYNC k+1 right after cycle k's RPDOs (deterministic)\n"
    "  --service               service mode: hold the measured pose after the CiA 402 walk and take\n"
    "                          motion commands and configuration over SDO (node 127, docs/motion.md);\n"
    "                          runs until SIGINT/SIGTERM, or for --duration S if given; a stop\n"
    "                          command or a fault parks it (drives quick-stopped, SDO served) until\n"
    "                          a hold or fault reset walks the drives again\n"
    "  --script-out FILE       with --service: write each command the supervisor took, keyed by the\n"
    "                          cycle that took it, and each configuration write, in ftsmc-sim --script's\n"
    "                          format (docs/ftsmc-sim.md), with an end line: ftsmc-sim --script FILE with the\n"
    "                          same flags replays the run in-process\n"
    "  --store FILE            with --service: the configuration record (0x1010 store, 0x1011 restore\n"
    "                          defaults, 0x2102) in FILE, loaded at start; a stored law and limits\n"
    "                          replace the flags' (the flags' are the defaults) [in memory, for the\n"
    "                          process: every start begins from the flags]\n"
    "  --torque-limit NM       output clamp before the wire [%g]\n"
    "  --boot-timeout-ms N     wait for boot-up/heartbeat of the drives [%u]\n"
    "  --hb-timeout-ms N       drive heartbeat consumer timeout [%u]\n"
    "  --sdo-timeout-ms N      wait for each SDO answer during configuration [%u]\n"
    "  --feedback-timeout-ms N lockstep: a cycle without both TPDOs this long is missed [%u]\n"
    "  --miss-limit N          cycles in a row without a drive's TPDO -> fault [%u]; a missed\n"
    "                          cycle holds the previous torque\n"
    "  --frames-lost-limit N   received frames the socket/controller may drop before the\n"
    "                          frames_lost fault (0..1000000) [%u; 0: the first latches]\n"
    "  --sched-fifo PRIO       run under SCHED_FIFO at PRIO (1..99; needs CAP_SYS_NICE) [off]\n"
    "  --mlockall              lock all pages in RAM (mlockall; needs CAP_IPC_LOCK) [off]\n"
    "  --no-batch              one syscall per frame (no recvmmsg/sendmmsg; for benchmarks)\n"
    "  --spin-us N             busy-poll the socket up to N us before sleeping (0..100000; a vCPU\n"
    "                          busy while waiting; pays only with the drives on another CPU;\n"
    "                          ignored when this process may run on one CPU only) [0]\n"
    "  --telemetry-divider N   telemetry TPDOs of node 127 every N cycles, 0 = off, >= 8 [%u]\n"
    "  --csv FILE              t,q1,q2,dq1,dq2,qd1,qd2,dqd1,dqd2,u1,u2,s1,s2,phase (with --service\n"
    "                          also state,time_to_tf,command,refusal,move_refusal: docs/ftsmc-sim.md)\n"
    "  --summary-json FILE     tracking figures (as ftsmc-sim's, from the measurements), fault,\n"
    "                          cycles, boot time, latency percentiles, deadline misses\n"
    "  --paper-params          start from the paper's printed parameters (v = 5, eps = 0.001, paper\n"
    "                          layers; faults at 2.5 s over the bus) instead of the bus tuning\n"
    "  --print-defaults        print the defaults as JSON (the bus tuning as law flags, ...) and exit\n"
    "law (defaults here: the bus tuning%s,\n"
    "     docs/paper-reproduction.md section 4; the [values] below are the paper's):\n%s"
    "exit status: 0 done or stopped by SIGINT/SIGTERM, 1 CAN interface unusable, 2 usage,\n"
    "             3 fault latched at the end (code on stderr and in the summary; --service: a\n"
    "             fault that a fault reset cleared is not)\n";

double now_s(uint64_t t0_us, uint64_t now_us) { return static_cast<double>(now_us - t0_us) * 1e-6; }

struct Logger {
  const ftsmc::hal::PosixMonotonicClock* clock = nullptr;
  uint64_t t0_us = 0;
  double dt_s = 1e-3;
  bool want_csv = false;
  std::string csv;
  std::vector<uint32_t> latency_us;
  ftsmc::sim::TrackingStats* tracking = nullptr;
  uint64_t running_since_us = 0;
  uint64_t boot_ms = 0;
  uint32_t faults = 0;  // latched in the process (service mode: also those a fault reset cleared)
  // The port's receive losses (SocketCanPort::rx_lost()) when the task
  // started and when a fault latched (read in on_fault, inside the poll
  // that latched): the summary's rx_lost_at_fault, which a frames_lost
  // detail must equal. The port keeps counting after the latch (the quick
  // stop's polls and the drain), so the final counts can be higher.
  const ftsmc::hal::SocketCanPort* port = nullptr;
  uint32_t rx_lost_at_start = 0;
  uint32_t rx_lost_at_fault = 0;

  void log(const char* fmt, ...) __attribute__((format(printf, 2, 3))) {
    std::fprintf(stderr, "[controller %10.6f] ", now_s(t0_us, clock->now_us()));
    va_list ap;
    va_start(ap, fmt);
    std::vfprintf(stderr, fmt, ap);
    va_end(ap);
    std::fputc('\n', stderr);
  }
  // The cycle's bookkeeping (tracking figures, CSV row) is deferred until
  // the cycle's frames have left (drain(), after port.flush() in the main
  // loop): the drives then integrate the plant while we format the row,
  // instead of waiting for it. Same rows, same order.
  std::vector<ftsmc::CycleRecord> pending;
  // Service mode: the supervisor's columns of each pending row, and the
  // commands it took (--script-out). `svc` is the task's service state.
  const ftsmc::task::Service* svc = nullptr;
  std::vector<ftsmc::sim::ServiceColumns> pending_svc;
  std::string script;
  bool have_cycle = false;
  uint32_t last_k = 0;  // of the last completed cycle
  uint32_t next_k() const { return have_cycle ? last_k + 1u : 0u; }
  uint32_t end_k = 0;   // past every recorded command: the end line's least cycle
  void on_cycle(const ftsmc::CycleRecord& r) {
    latency_us.push_back(static_cast<uint32_t>(std::min<uint64_t>(r.command_us - r.sync_us, 0xFFFFFFFFu)));
    pending.push_back(r);
    if (svc != nullptr) {
      const ftsmc::motion::Output& o = svc->out;
      const uint16_t cw = svc->command_applied ? svc->command.controlword : uint16_t{0};
      pending_svc.push_back(ftsmc::sim::ServiceColumns{static_cast<uint8_t>(o.state), o.time_to_tf_s, cw,
                                                       static_cast<uint8_t>(o.refusal),
                                                       static_cast<uint8_t>(o.move_refusal)});
      if (svc->command_applied) note_command(r.k, svc->command);
    }
    have_cycle = true;
    last_k = r.k;
  }
  // A command the supervisor took in cycle k, as a script line.
  void note_command(uint32_t k, const ftsmc::motion::CommandFrame& f) {
    using ftsmc::motion::Command;
    ftsmc::sim::ScriptCommand c;
    c.k = k;
    switch (static_cast<Command>(f.controlword)) {
      case Command::kMove:
        c.op = ftsmc::sim::ScriptOp::kMove;
        c.q_rad[0] = f.q_target_rad[0];
        c.q_rad[1] = f.q_target_rad[1];
        c.D_s = f.D_s;
        break;
      case Command::kHold: c.op = ftsmc::sim::ScriptOp::kHold; break;
      case Command::kStop: c.op = ftsmc::sim::ScriptOp::kStop; break;
      case Command::kFaultReset: c.op = ftsmc::sim::ScriptOp::kFaultReset; break;
      default:
        // No script command yet (waypoints start): the replay would differ.
        script += "# " + std::to_string(k) + ": controlword " + std::to_string(f.controlword) +
                  " has no script command; the replay will differ from here\n";
        return;
    }
    script += ftsmc::sim::format_command(c) + "\n";
    end_k = std::max(end_k, k + 1u);
  }
  // A configuration write the SDO server applied: it reaches the
  // supervisor in the next cycle's step.
  void on_config_write(uint16_t index, uint8_t sub, uint32_t raw) {
    if (svc == nullptr) return;
    ftsmc::sim::ScriptCommand c;
    c.k = next_k();
    c.op = ftsmc::sim::ScriptOp::kSet;
    c.index = index;
    c.sub = sub;
    c.raw = raw;
    script += ftsmc::sim::format_command(c) + "\n";
    end_k = std::max(end_k, c.k + 1u);
  }
  void drain() {
    for (size_t i = 0; i < pending.size(); ++i) record(pending[i], i < pending_svc.size() ? &pending_svc[i] : nullptr);
    pending.clear();
    pending_svc.clear();
  }
  void record(const ftsmc::CycleRecord& r, const ftsmc::sim::ServiceColumns* m) {
    // Tracking figures from the measurements (the controller cannot see the
    // true plant; ftsmc-sim's summary uses the true state).
    double e[2], de[2];
    for (int i = 0; i < 2; ++i) {
      e[i] = static_cast<double>(r.m.q_rad[i]) - static_cast<double>(r.ref.q_rad[i]);
      de[i] = static_cast<double>(r.m.dq_radps[i]) - static_cast<double>(r.ref.dq_radps[i]);
    }
    const double t = static_cast<double>(r.k) * dt_s;
    tracking->add(r.k, t, e, de, r.torque_Nm, r.cmd.s, r.cmd.phase);
    if (!want_csv) return;
    // Same format as ftsmc-sim: t as double k * dt.
    if (m != nullptr) {
      ftsmc::sim::append_service_csv_row(csv, t, r.m, r.ref, r.torque_Nm, r.cmd.s, r.cmd.phase, *m);
      return;
    }
    ftsmc::sim::append_csv_row(csv, t, r.m, r.ref, r.torque_Nm, r.cmd.s, r.cmd.phase);
  }
  void on_state(ftsmc::TaskState s) {
    log("state %s", ftsmc::to_string(s));
    if (s == ftsmc::TaskState::kParked) {
      log("parked: drives quick-stopped, node 127 serves SDO; a hold (from stopped) or a fault reset "
          "walks the drives again");
    }
    if (s == ftsmc::TaskState::kRunning && running_since_us != 0) {
      log("both drives operation enabled again; the hold re-arms on the measured pose");
    } else if (s == ftsmc::TaskState::kRunning) {
      running_since_us = clock->now_us();
      boot_ms = (running_since_us - t0_us) / 1000u;
      log("both drives operation enabled after %llu ms; cyclic exchange starts",
          static_cast<unsigned long long>(boot_ms));
    }
  }
  void on_fault(const ftsmc::FaultReport& f) {
    ++faults;
    if (port != nullptr) rx_lost_at_fault = port->rx_lost() - rx_lost_at_start;
    log("FAULT %u (%s) node %u detail 0x%X at cycle %u in state %s: zero torque, quick stop",
        static_cast<unsigned>(f.fault), ftsmc::to_string(f.fault), f.node, f.detail, f.cycle,
        ftsmc::to_string(f.state));
  }
  void on_note(const char* what, uint8_t node, uint32_t value) {
    log("node %u: %s (0x%X)", node, what, value);
  }
};

// --print-defaults: what the tests and docs would otherwise restate, from
// the sources that set it: the bus tuning as the law flags that take the
// paper's parameters to it (law::kBusTuning), the node ids and the
// telemetry divider (ControlConfig), and the CiA 301 function codes the
// COB-IDs are made of (canopen/cia301.hpp).
void print_defaults() {
  using namespace ftsmc;
  const ControlConfig c;
  std::string j = "{\"bus_tuning_flags\": [";
  const std::vector<std::string> flags = cli::law_flags_from(law::kPaperParams, law::kBusTuning);
  for (size_t i = 0; i < flags.size(); ++i) j += (i ? ", \"" : "\"") + flags[i] + "\"";
  j += "], \"drive_nodes\": [" + std::to_string(c.node_id[0]) + ", " + std::to_string(c.node_id[1]) + "]";
  j += ", \"controller_node\": " + std::to_string(c.own_node_id);
  j += ", \"telemetry_divider\": " + std::to_string(c.telemetry_divider);
  const struct {
    const char* name;
    uint32_t code;
  } kCodes[] = {{"nmt", canopen::kCobNmt},         {"sync", canopen::kCobSync},
                {"emcy", canopen::kCobEmcy},       {"tpdo1", canopen::kCobTpdo1},
                {"tpdo2", canopen::kCobTpdo2},     {"rpdo1", canopen::kCobRpdo1},
                {"sdo_tx", canopen::kCobSdoTx},    {"sdo_rx", canopen::kCobSdoRx},
                {"heartbeat", canopen::kCobHeartbeat}};
  j += ", \"function_codes\": {";
  for (size_t i = 0; i < sizeof kCodes / sizeof kCodes[0]; ++i) {
    j += std::string(i ? ", \"" : "\"") + kCodes[i].name + "\": " + std::to_string(kCodes[i].code);
  }
  j += "}}\n";
  std::fputs(j.c_str(), stdout);
}

uint32_t percentile(std::vector<uint32_t> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = static_cast<size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size()))) ;
  return v[std::min(v.size() - 1, i == 0 ? 0 : i - 1)];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ftsmc;
  ControlConfig cfg;
  // Safe default: the law tuned for a bus with one sample of delay
  // (docs/paper-reproduction.md, section 4). The paper's printed set (v = 5)
  // does not satisfy its own sliding condition for the stated mass error
  // and faults at 2.5 s; it stays one flag away for reproduction. Law flags
  // apply on top of either set, in any order.
  cfg.law = law::kBusTuning;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--paper-params") cfg.law = law::kPaperParams;
  }
  const char* env_iface = std::getenv("FTSMC_CAN_IFACE");
  std::string iface = env_iface && *env_iface ? env_iface : "vcan0";
  std::string csv_path, json_path, store_path, script_out_path;
  double duration_s = 10.0;
  bool duration_given = false;
  int fifo_prio = 0;
  bool want_mlockall = false;
  bool batching = true;
  uint32_t spin_us = 0;
  auto fail = [](const std::string& m) {
    std::fprintf(stderr, "ftsmc-controller: %s\n", m.c_str());
    return 2;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "-h" || flag == "--help") {
      std::string tuning;
      for (const std::string& w : cli::law_flags_from(law::kPaperParams, law::kBusTuning)) tuning += " " + w;
      const ControlConfig d;
      std::printf(kUsage, static_cast<unsigned>(d.node_id[0]), static_cast<unsigned>(d.node_id[1]),
                  static_cast<unsigned>(d.rate_hz), static_cast<double>(d.torque_limit_Nm),
                  static_cast<unsigned>(d.boot_timeout_ms), static_cast<unsigned>(d.heartbeat_timeout_ms),
                  static_cast<unsigned>(d.sdo_timeout_ms), static_cast<unsigned>(d.lockstep_feedback_timeout_ms),
                  static_cast<unsigned>(d.feedback_miss_limit), static_cast<unsigned>(d.frames_lost_limit),
                  static_cast<unsigned>(d.telemetry_divider), tuning.c_str(), cli::law_flags_help());
      return 0;
    }
    if (flag == "--print-defaults") {
      print_defaults();
      return 0;
    }
    if (flag == "--lockstep") {
      cfg.lockstep = true;
      continue;
    }
    if (flag == "--service") {
      cfg.service = true;
      continue;
    }
    if (flag == "--mlockall") {
      want_mlockall = true;
      continue;
    }
    if (flag == "--no-batch") {
      batching = false;
      continue;
    }
    if (flag == "--paper-params") continue;  // applied above
    if (i + 1 >= argc) return fail(flag + ": missing value (see --help)");
    const char* value = argv[++i];
    std::string err;
    const int r = cli::parse_law_flag(flag, value, cfg.law, err);
    if (r < 0) return fail(err);
    if (r > 0) continue;
    double d = 0;
    float fl = 0;
    int64_t n = 0;
    if (flag == "--iface") {
      iface = value;
    } else if (flag == "--nodes") {
      unsigned a = 0, b = 0;
      char tail = 0;
      if (std::sscanf(value, "%u,%u%c", &a, &b, &tail) != 2 || a < 1 || a > 127 || b < 1 ||
          b > 127 || a == b)
        return fail("--nodes: two distinct node ids 1..127, e.g. 1,2");
      cfg.node_id[0] = static_cast<uint8_t>(a);
      cfg.node_id[1] = static_cast<uint8_t>(b);
    } else if (flag == "--rate-hz") {
      if (!cli::parse_int(value, n) || n < 10 || n > 10000)
        return fail("--rate-hz: must be an integer in [10, 10000] Hz");
      cfg.rate_hz = static_cast<uint32_t>(n);
    } else if (flag == "--duration") {
      if (!cli::parse_double(value, d) || !(d > 0.0) || d > 3600.0)
        return fail("--duration: must be a number in (0, 3600] s");
      duration_s = d;
      duration_given = true;
    } else if (flag == "--torque-limit") {
      if (!cli::parse_float(value, fl) || !(fl > 0.0f) || fl > 327.0f)
        return fail("--torque-limit: must be in (0, 327] N m (int16 wire range)");
      cfg.torque_limit_Nm = fl;
    } else if (flag == "--boot-timeout-ms" || flag == "--hb-timeout-ms" || flag == "--sdo-timeout-ms" ||
               flag == "--feedback-timeout-ms" || flag == "--miss-limit") {
      if (!cli::parse_int(value, n) || n < 1 || n > 600000) return fail(flag + ": must be in [1, 600000]");
      const uint32_t u = static_cast<uint32_t>(n);
      if (flag == "--boot-timeout-ms") cfg.boot_timeout_ms = cfg.enable_timeout_ms = u;
      if (flag == "--hb-timeout-ms") cfg.heartbeat_timeout_ms = u;
      if (flag == "--sdo-timeout-ms") cfg.sdo_timeout_ms = u;
      if (flag == "--feedback-timeout-ms") cfg.lockstep_feedback_timeout_ms = u;
      if (flag == "--miss-limit") cfg.feedback_miss_limit = u;
    } else if (flag == "--spin-us") {
      if (!cli::parse_int(value, n) || n < 0 || n > 100000) return fail("--spin-us: must be in [0, 100000]");
      spin_us = static_cast<uint32_t>(n);
    } else if (flag == "--sched-fifo") {
      if (!cli::parse_int(value, n) || n < 1 || n > 99) return fail("--sched-fifo: priority in [1, 99]");
      fifo_prio = static_cast<int>(n);
    } else if (flag == "--frames-lost-limit") {
      if (!cli::parse_int(value, n) || n < 0 || n > 1000000) return fail(flag + ": must be in [0, 1000000]");
      cfg.frames_lost_limit = static_cast<uint32_t>(n);
    } else if (flag == "--telemetry-divider") {
      if (!cli::parse_int(value, n) || n < 0 || n > 1000000 || (n > 0 && n < kTelemetryMinDivider)) {
        return fail(flag + ": must be 0 (off) or in [8, 1000000] (bus budget, docs/hil.md)");
      }
      cfg.telemetry_divider = static_cast<uint32_t>(n);
    } else if (flag == "--csv") {
      csv_path = value;
    } else if (flag == "--summary-json") {
      json_path = value;
    } else if (flag == "--script-out") {
      if (*value == '\0') return fail("--script-out: a file path");
      script_out_path = value;
    } else if (flag == "--store") {
      if (*value == '\0') return fail("--store: a file path");
      store_path = value;
    } else {
      return fail("unknown flag '" + flag + "' (see --help)");
    }
  }
  // The law's prediction period is the control period, computed as the
  // control task computes dt_s (ftsmc-sim does the same: sim::loop_law).
  if (cfg.law.delay_periods > 0) cfg.law.period_s = 1.0f / static_cast<float>(cfg.rate_hz);
  const law::ParamStatus ps = law::validate(cfg.law);
  if (ps != law::ParamStatus::kOk) return fail(std::string(cli::flag_for(ps)) + ": " + law::to_string(ps));
  cfg.cycles = cfg.service ? 0u : static_cast<uint32_t>(std::llround(duration_s * static_cast<double>(cfg.rate_hz))) + 1;
  if (!store_path.empty() && !cfg.service) return fail("--store: only with --service (the record is service mode's)");
  if (!script_out_path.empty() && !cfg.service) return fail("--script-out: only with --service (it records its commands)");
  const ConfigStatus cs = validate(cfg);
  if (cs != ConfigStatus::kOk) return fail(std::string("configuration: ") + to_string(cs));

  hal::SocketCanPort port;
  const task::RxIds rx = task::rx_ids(cfg.node_id, cfg.own_node_id);  // the ids ControlTask receives (its SDO server's too)
  for (size_t k = 0; k < rx.count; ++k) port.add_filter(rx.id[k]);
  if (port.open(iface.c_str()) != hal::OpenStatus::kOk) {
    std::fprintf(stderr, "ftsmc-controller: %s\n", port.message());
    return 1;
  }
  port.set_batching(batching);
  ftsmc::cli::install_stop_handler(on_signal);

  const hal::PosixMonotonicClock clock;
  Logger obs;
  obs.clock = &clock;
  obs.t0_us = clock.now_us();
  obs.dt_s = 1.0 / static_cast<double>(cfg.rate_hz);
  ftsmc::sim::TrackingStats tracking(cfg.law, static_cast<double>(cfg.rate_hz));
  obs.tracking = &tracking;
  obs.want_csv = !csv_path.empty();
  if (obs.want_csv) {
    obs.csv.reserve(static_cast<size_t>(cfg.cycles) * 200 + 64);
    obs.csv += cfg.service ? ftsmc::sim::kServiceCsvHeader : ftsmc::sim::kCsvHeader;
  }
  obs.latency_us.reserve(cfg.cycles);
  obs.pending.reserve(64);
  // Real-time knobs, after the buffers above are allocated (mlockall then
  // pins them too). A refusal is logged and recorded, not fatal.
  bool fifo_ok = false, mlock_ok = false;
  if (fifo_prio > 0) {
    sched_param sp{};
    sp.sched_priority = fifo_prio;
    fifo_ok = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
    if (!fifo_ok) obs.log("SCHED_FIFO %d refused: %s", fifo_prio, std::strerror(errno));
  }
  if (want_mlockall) {
    mlock_ok = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    if (!mlock_ok) obs.log("mlockall refused: %s", std::strerror(errno));
  }
  if (spin_us > 0 && hal::allowed_cpus() < 2) {
    obs.log("--spin-us %u ignored: this process may run on one CPU only, where spinning keeps the "
            "drive sim it waits for off the CPU", spin_us);
    spin_us = 0;
  }
  const PaperReference ref;
  ControlTask<hal::SocketCanPort, hal::PosixMonotonicClock, Logger, Reference, task::Pacing, /*kService=*/true> task(
      port, clock, cfg, ref, obs);
  if (cfg.service) {
    obs.svc = &task.service();
    obs.script = "# ftsmc-controller --service --script-out: the commands the supervisor took, by cycle\n";
  }
  obs.log("on %s, nodes %u and %u, %u Hz, %u cycles, %s", iface.c_str(), cfg.node_id[0],
          cfg.node_id[1], cfg.rate_hz, cfg.cycles, cfg.lockstep ? "lockstep" : "real time");
  // The per-cycle frame set's worst case (bit stuffing), for this rate on a
  // 1 Mbit/s classic bus; above 70 % a real bus leaves too little room for
  // heartbeats, EMCY and retransmissions after errors.
  const float load = canopen::bus_load_percent(ftsmc::kDrives, cfg.rate_hz, 1000000);
  obs.log("worst-case bus load: %u bit/cycle = %.1f %% of 1 Mbit/s at %u Hz%s",
          canopen::cycle_bits(ftsmc::kDrives), static_cast<double>(load), cfg.rate_hz,
          load > 70.0f ? " -- ABOVE the 70 % budget" : "");
  obs.port = &port;
  obs.rx_lost_at_start = port.rx_lost();  // what task.start() reads as its origin
  // The configuration record: in FILE (--store) or in RAM for this process.
  // 256-byte slots hold the record's header and its payload.
  using FileStore = hal::RecordStore<hal::posix::FileSlots<256>>;
  using RamStore = hal::RecordStore<hal::MemorySlots<256>>;
  hal::posix::FileSlots<256> file_slots(store_path);
  hal::MemorySlots<256> ram_slots;
  FileStore file_store(file_slots, motion::kConfigVersion);
  RamStore ram_store(ram_slots, motion::kConfigVersion);
  const task::ConfigStorage storage =
      store_path.empty() ? task::config_storage(ram_store) : task::config_storage(file_store);
  if (cfg.service) obs.log("configuration record: %s", store_path.empty() ? "in memory" : store_path.c_str());
  task.start(&storage);
  bool by_signal = false;
  // Waits for a frame, those that had to sleep (the spin, if any, saw
  // nothing), and those ended by a frame.
  uint64_t waits = 0, sleeps = 0, wakeups = 0;
  // Service mode with --duration: the process's run time, whatever the
  // supervisor did in it (a scripted run ends as SIGTERM would end it).
  const uint64_t service_end_us =
      cfg.service && duration_given ? clock.now_us() + static_cast<uint64_t>(std::llround(duration_s * 1e6)) : 0;
  while (!task.done()) {
    if (g_stop) {
      by_signal = true;
      obs.log("signal: stopping the drives (zero torque, quick stop)");
      task.stop();
      break;
    }
    if (service_end_us != 0 && clock.now_us() >= service_end_us) {
      obs.log("--duration reached: stopping the drives (zero torque, quick stop)");
      task.stop();
      break;
    }
    task.poll();
    port.flush();  // this cycle's frames in one sendmmsg: the drives wake once
    obs.drain();   // then the CSV row, while the drives integrate
    if (task.done()) break;
    if (!port.rx_pending()) {
      ++waits;
      // Frames the kernel pushed back are retried soon (SocketCanPort::wake_by_us).
      const uint64_t until = port.wake_by_us(clock.now_us(), task.next_deadline_us());
      bool slept = false;
      if (hal::wait_readable_spin(port.fd(), until, clock, spin_us, &slept)) ++wakeups;
      if (slept) ++sleeps;
    }
  }
  // Let the quick-stop frames leave the socket before it closes (the
  // task's queue into the port's, the port's into the kernel's).
  for (int n = 0; n < 5; ++n) {
    task.poll();
    port.flush();
  }
  port.drain(clock, 100000);
  obs.drain();
  const uint64_t end_us = clock.now_us();

  const FaultReport& f = task.fault();
  const uint32_t p50 = percentile(obs.latency_us, 50), p90 = percentile(obs.latency_us, 90),
                 p99 = percentile(obs.latency_us, 99), p999 = percentile(obs.latency_us, 99.9),
                 pmax = percentile(obs.latency_us, 100);
  const uint64_t deadline_misses = task.late_cycles() + task.incomplete_cycles() + task.tick_misses();
  obs.log("%u cycles; latency SYNC->TPDOs->RPDO us p50 %u p90 %u p99 %u p99.9 %u max %u; "
          "deadline misses %llu (late cycles %u, incomplete cycles %u, missed ticks %llu); "
          "replaced feedback %u",
          task.cycles_done(), p50, p90, p99, p999, pmax,
          static_cast<unsigned long long>(deadline_misses), task.late_cycles(), task.incomplete_cycles(),
          static_cast<unsigned long long>(task.tick_misses()), task.replaced_feedback());
  int rc = 0;
  if (f.fault != TaskFault::kNone) rc = 3;
  if (cfg.service) {
    obs.log("service mode: %u fault(s) latched in the run, %s at the end", obs.faults,
            f.fault == TaskFault::kNone ? "none latched" : to_string(f.fault));
  }
  if (!script_out_path.empty()) {
    // A stop ends the run in the cycle that takes it, before on_cycle.
    const task::Service& s = task.service();
    if (s.command_applied && s.command.controlword == static_cast<uint16_t>(motion::Command::kStop) &&
        s.out.quick_stop) {
      obs.note_command(obs.next_k(), s.command);
    }
    obs.script += std::to_string(std::max(obs.end_k, obs.next_k())) + " end\n";
    if (!ftsmc::cli::write_file_atomic(script_out_path, obs.script)) {
      std::fprintf(stderr, "ftsmc-controller: cannot write %s: %s\n", script_out_path.c_str(), std::strerror(errno));
      if (rc == 0) rc = 1;
    }
  }
  if (!csv_path.empty() && !ftsmc::cli::write_file_atomic(csv_path, obs.csv)) {
    std::fprintf(stderr, "ftsmc-controller: cannot write %s: %s\n", csv_path.c_str(), std::strerror(errno));
    if (rc == 0) rc = 1;
  }
  if (!json_path.empty()) {
    char j[4096];
    const double run_s = obs.running_since_us ? now_s(obs.running_since_us, end_us) : 0.0;
    std::snprintf(
        j, sizeof j,
        "{\n  \"tool\": \"ftsmc-controller\", \"iface\": \"%s\", \"rate_hz\": %u, \"lockstep\": %s,\n"
        "  \"cycles_planned\": %u, \"cycles_done\": %u, \"state\": \"%s\", \"stopped_by_signal\": %s,\n"
        "  \"boot_ms\": %llu, \"run_s\": %.6f,\n"
        "  \"tracking_from\": \"measurements\",\n%s"
        "  \"fault\": {\"code\": %u, \"name\": \"%s\", \"node\": %u, \"detail\": %u, \"cycle\": %u, "
        "\"state\": \"%s\"},\n"
        "  \"latency_us\": {\"what\": \"SYNC sent -> both TPDO1 received -> both RPDO1 sent\", "
        "\"n\": %zu, \"p50\": %u, \"p90\": %u, \"p99\": %u, \"p999\": %u, \"max\": %u},\n"
        "  \"deadline_us\": %u, \"deadline_misses\": %llu, \"late_cycles\": %u, \"incomplete_cycles\": %u, \"missed_ticks\": %llu,\n"
        "  \"replaced_feedback\": %u, \"syncs_sent\": %u,\n"
        "  \"error_frames\": %u, \"bus_state\": \"%s\", \"rx_socket_drops\": %u, "
        "\"rx_controller_overflows\": %u, \"rx_lost_at_fault\": %u, \"tx_would_block\": %llu, \"torque_limit_Nm\": %.9g,\n"
        "  \"sched_fifo_prio\": %d, \"mlockall\": %s, \"batched_io\": %s,\n"
        "  \"spin_us\": %u, \"waits\": %llu, \"sleeps\": %llu, \"wakeups_by_frame\": %llu\n}\n",
        iface.c_str(), cfg.rate_hz, cfg.lockstep ? "true" : "false", cfg.cycles, task.cycles_done(),
        to_string(task.state()), by_signal ? "true" : "false",
        static_cast<unsigned long long>(obs.boot_ms), run_s,
        ftsmc::sim::tracking_json(tracking.result()).c_str(), static_cast<unsigned>(f.fault),
        to_string(f.fault), f.node, f.detail, f.cycle, to_string(f.state), obs.latency_us.size(),
        p50, p90, p99, p999, pmax, 1000000u / cfg.rate_hz,
        static_cast<unsigned long long>(deadline_misses), task.late_cycles(), task.incomplete_cycles(),
        static_cast<unsigned long long>(task.tick_misses()), task.replaced_feedback(), task.syncs_sent(), task.error_frames(),
        hal::to_string(port.bus_state()), port.socket_drops(), port.controller_overflows(), obs.rx_lost_at_fault,
        static_cast<unsigned long long>(port.would_block_tx()), static_cast<double>(cfg.torque_limit_Nm), fifo_ok ? fifo_prio : 0,
        mlock_ok ? "true" : "false", batching ? "true" : "false",
        spin_us, static_cast<unsigned long long>(waits), static_cast<unsigned long long>(sleeps),
        static_cast<unsigned long long>(wakeups));
    if (!ftsmc::cli::write_file_atomic(json_path, j)) {
      std::fprintf(stderr, "ftsmc-controller: cannot write %s: %s\n", json_path.c_str(), std::strerror(errno));
      if (rc == 0) rc = 1;
    }
  }
  if (f.fault != TaskFault::kNone) {
    std::fprintf(stderr, "ftsmc-controller: fault %u (%s) node %u detail 0x%X\n",
                 static_cast<unsigned>(f.fault), to_string(f.fault), f.node, f.detail);
  }
  return rc;
}
