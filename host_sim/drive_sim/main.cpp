// ftsmc-drive-sim: two simulated CiA 402 joint drives (CST mode) and the true
// coupled two-link plant on one SocketCAN interface. See docs/hil.md.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <string>
#include <vector>

#include "cli.hpp"
#include "drive_core.hpp"
#include "inject.hpp"
#include "ftsmc/hal/socketcan_port.hpp"

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

const char* kUsage =
    "usage: ftsmc-drive-sim [options]\n"
    "  --iface NAME              CAN interface [$FTSMC_CAN_IFACE or vcan0]\n"
    "  --nodes A,B               node ids of joint 1 and 2 [1,2]\n"
    "  --controller-node N       controller heartbeat id watched [127]\n"
    "  --lockstep                advance the plant exactly 1/rate per SYNC (deterministic)\n"
    "  --rate-hz R               control rate of lockstep mode [1000]\n"
    "  --lockstep-max-rate-hz R  lockstep: answer at most R SYNCs per second of wall time, so that\n"
    "                            other processes (a client under emulation) get the CPU; 0 = as fast\n"
    "                            as the controller goes [0]\n"
    "  --heartbeat-ms N          heartbeat producer period [100]\n"
    "  --hb-timeout-ms N         controller heartbeat timeout, 0 = off [1000]\n"
    "  --watchdog-syncs N        SYNCs without RPDO before quick stop [10]\n"
    "  --watchdog-ms N           time without RPDO before quick stop, 0 = off [500]\n"
    "  --sync-period-us N        CiA 301 0x1006 communication cycle period, 0 = off [1e6/rate-hz]\n"
    "  --sync-timeout-periods N  real time: periods without SYNC before quick stop, 0 = off [5]\n"
    "  --torque-limit NM         drive torque limit [300]\n"
    "  --position-limit RAD      |q| limit -> fault + EMCY [6]\n"
    "  --velocity-limit RADPS    |dq| limit -> fault + EMCY [50]\n"
    "  --boot-delay-ms N         NMT reset: silent for N ms, then boot-up (real drives: 50-300) [0]\n"
    "  --no-disturbance          plant without the paper's u_d(t)\n"
    "  --max-runtime S           exit after S seconds (safety net for tests) [0 = never]\n"
    "  --exit-on-stop            exit (status 3) once both drives have quick-stopped or faulted after running\n"
    "  --no-batch                one syscall per frame (no recvmmsg/sendmmsg; for benchmarks)\n"
    "  --no-speculate            lockstep: integrate the plant at the SYNC, not ahead of it (for benchmarks)\n"
    "  --spin-us N               busy-poll the socket up to N us before sleeping (a vCPU busy while\n"
    "                            waiting; pays only with the controller on another CPU; ignored\n"
    "                            when this process may run on one CPU only) [0]\n"
    "  --inject NODE:CYCLE:KIND[:ARG]  fault injection on the TX path (repeatable; host_sim/drive_sim/inject.hpp):\n"
    "                            drop[:N] delay:D dup dlc:L garbage jump:COUNTS cobid:NODE hbstop emcy:CODE\n"
    "                            reboot preop sdo-silent exit; CYCLE = index of the node's TPDO1\n"
    "  --seed N                  seed of the injected garbage bytes [1]\n"
    "exit status: 0 stopped by SIGINT/SIGTERM or --max-runtime, 1 CAN interface unusable, 2 usage,\n"
    "             3 --exit-on-stop, 4 injected exit\n";

bool parse_u32(const char* s, uint32_t& out) {
  int64_t v = 0;
  if (!ftsmc::cli::parse_int(s, v) || v < 0 || v > 0xFFFFFFFFll) return false;
  out = static_cast<uint32_t>(v);
  return true;
}
bool parse_pos_double(const char* s, double& out) {
  double v = 0.0;
  if (!ftsmc::cli::parse_double(s, v) || !(v > 0.0) || !(v < 1e9)) return false;
  out = v;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ftsmc;
  drive::DriveConfig cfg;
  cfg.lockstep = false;
  const char* env_iface = std::getenv("FTSMC_CAN_IFACE");
  std::string iface = env_iface && *env_iface ? env_iface : "vcan0";
  double max_runtime_s = 0.0;
  uint32_t lockstep_max_rate_hz = 0;
  bool exit_on_stop = false;
  bool batching = true;
  uint32_t spin_us = 0;
  bool sync_period_set = false;
  std::vector<drive::FaultSpec> faults;
  uint32_t seed = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    auto need = [&](const char* what) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "ftsmc-drive-sim: %s needs %s\n", f.c_str(), what);
        std::exit(2);
      }
      return argv[++i];
    };
    auto bad = [&](const char* v) {
      std::fprintf(stderr, "ftsmc-drive-sim: bad value '%s' for %s\n", v, f.c_str());
      std::exit(2);
    };
    uint32_t u = 0;
    double d = 0.0;
    if (f == "-h" || f == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (f == "--iface") {
      iface = need("a name");
    } else if (f == "--nodes") {
      const char* v = need("A,B");
      unsigned a = 0, b = 0;
      char tail = 0;
      if (std::sscanf(v, "%u,%u%c", &a, &b, &tail) != 2 || a < 1 || a > 127 || b < 1 || b > 127 || a == b)
        bad(v);
      cfg.node_id[0] = static_cast<uint8_t>(a);
      cfg.node_id[1] = static_cast<uint8_t>(b);
    } else if (f == "--controller-node") {
      const char* v = need("an id");
      if (!parse_u32(v, u) || u < 1 || u > 127) bad(v);
      cfg.controller_node_id = static_cast<uint8_t>(u);
    } else if (f == "--lockstep") {
      cfg.lockstep = true;
    } else if (f == "--rate-hz") {
      const char* v = need("Hz");
      if (!parse_pos_double(v, d) || d < 10.0 || d > 10000.0) bad(v);
      cfg.rate_hz = d;
    } else if (f == "--heartbeat-ms") {
      const char* v = need("ms");
      if (!parse_u32(v, u) || u > 65535) bad(v);
      cfg.heartbeat_period_ms = u;
    } else if (f == "--hb-timeout-ms") {
      const char* v = need("ms");
      if (!parse_u32(v, u) || u > 65535) bad(v);
      cfg.controller_heartbeat_timeout_ms = u;
    } else if (f == "--watchdog-syncs") {
      const char* v = need("a count");
      if (!parse_u32(v, u) || u < 1) bad(v);
      cfg.watchdog_syncs = u;
    } else if (f == "--watchdog-ms") {
      const char* v = need("ms");
      if (!parse_u32(v, u)) bad(v);
      cfg.watchdog_ms = u;
    } else if (f == "--sync-period-us") {
      const char* v = need("us");
      if (!parse_u32(v, u) || u > 1000000) bad(v);
      cfg.sync_period_us = u;
      sync_period_set = true;
    } else if (f == "--sync-timeout-periods") {
      const char* v = need("a count");
      if (!parse_u32(v, u) || u > 100000) bad(v);
      cfg.sync_timeout_periods = u;
    } else if (f == "--inject") {
      const char* v = need("NODE:CYCLE:KIND[:ARG]");
      drive::FaultSpec s;
      std::string err;
      if (!drive::parse_fault(v, s, err)) {
        std::fprintf(stderr, "ftsmc-drive-sim: --inject %s\n", err.c_str());
        std::exit(2);
      }
      faults.push_back(s);
    } else if (f == "--seed") {
      const char* v = need("a number");
      if (!parse_u32(v, u)) bad(v);
      seed = u;
    } else if (f == "--torque-limit") {
      const char* v = need("N m");
      if (!parse_pos_double(v, d) || d > 327.67) bad(v);
      cfg.torque_limit_Nm = d;
    } else if (f == "--position-limit") {
      const char* v = need("rad");
      if (!parse_pos_double(v, d)) bad(v);
      cfg.position_limit_rad = d;
    } else if (f == "--velocity-limit") {
      const char* v = need("rad/s");
      if (!parse_pos_double(v, d)) bad(v);
      cfg.velocity_limit_radps = d;
    } else if (f == "--boot-delay-ms") {
      const char* v = need("ms");
      if (!parse_u32(v, u) || u > 10000) bad(v);
      cfg.boot_delay_ms = u;
    } else if (f == "--no-disturbance") {
      cfg.plant.disturbance = false;
    } else if (f == "--max-runtime") {
      const char* v = need("s");
      if (!parse_pos_double(v, d)) bad(v);
      max_runtime_s = d;
    } else if (f == "--lockstep-max-rate-hz") {
      const char* v = need("hz");
      if (!parse_u32(v, u) || u > 100000) bad(v);
      lockstep_max_rate_hz = u;
    } else if (f == "--exit-on-stop") {
      exit_on_stop = true;
    } else if (f == "--no-batch") {
      batching = false;
    } else if (f == "--no-speculate") {
      cfg.speculate = false;
    } else if (f == "--spin-us") {
      const char* v = need("us");
      if (!parse_u32(v, u) || u > 100000) bad(v);
      spin_us = u;
    } else {
      std::fprintf(stderr, "ftsmc-drive-sim: unknown flag '%s' (see --help)\n", f.c_str());
      return 2;
    }
  }

  if (!sync_period_set) cfg.sync_period_us = drive::sync_period_us_for(cfg.rate_hz);
  for (const drive::FaultSpec& s : faults) {
    if (s.node != cfg.node_id[0] && s.node != cfg.node_id[1]) {
      std::fprintf(stderr, "ftsmc-drive-sim: --inject: node %u is not one of --nodes %u,%u\n", s.node,
                   cfg.node_id[0], cfg.node_id[1]);
      return 2;
    }
  }

  hal::SocketCanPort port;
  // NMT, SYNC, the controller's heartbeat, and per node RPDO1 + SDO request.
  port.add_filter(canopen::kCobNmt);
  port.add_filter(canopen::kCobSync);
  port.add_filter(canopen::cob_id(canopen::kCobHeartbeat, cfg.controller_node_id));
  for (uint8_t n : cfg.node_id) {
    port.add_filter(canopen::cob_id(canopen::kCobRpdo1, n));
    port.add_filter(canopen::cob_id(canopen::kCobSdoRx, n));
  }
  // The drives do not model their own CAN controller's error state: on vcan
  // every socket of the interface gets the same error frames, and a bus-off
  // raised for the controller (tests/hil/hil_bus_state.py) would silence the
  // drives too (their port refuses to send while bus-off).
  port.set_error_frames(false);
  if (port.open(iface.c_str()) != hal::OpenStatus::kOk) {
    std::fprintf(stderr, "ftsmc-drive-sim: %s\n", port.message());
    return 1;
  }
  // Both TPDO1 of a SYNC leave in one sendmmsg (flush below), so the
  // controller wakes once per cycle (docs/benchmarks.md).
  port.set_batching(batching);
  ftsmc::cli::install_stop_handler(on_signal);

  const hal::PosixMonotonicClock clock;
  const uint64_t t0 = clock.now_us();
  auto log = [&](const std::string& s) {
    std::printf("[drive-sim %10.6f] %s\n", static_cast<double>(clock.now_us() - t0) * 1e-6, s.c_str());
    std::fflush(stdout);
  };
  drive::InjectingPort inj(port, faults, seed, log);
  drive::DriveSim sim(inj, cfg, log);
  inj.attach(&sim);
  log(std::string("on ") + iface + (cfg.lockstep ? ", lockstep" : ", real time"));
  if (spin_us > 0 && ftsmc::hal::allowed_cpus() < 2) {
    log("--spin-us " + std::to_string(spin_us) + " ignored: this process may run on one CPU only, where "
        "spinning keeps the controller it waits for off the CPU");
    spin_us = 0;
  }
  sim.power_on(clock.now_us());
  bool was_running = false;
  int rc = 0;
  // --lockstep-max-rate-hz: after a SYNC, the next is read no earlier than
  // one wall-clock period later (the controller waits for the TPDOs it
  // answers, so the whole loop slows down; the plant's dt is unchanged).
  const uint64_t min_sync_gap_us =
      cfg.lockstep && lockstep_max_rate_hz > 0 ? 1000000u / lockstep_max_rate_hz : 0u;
  uint64_t syncs_seen = 0, hold_until_us = 0;
  while (!g_stop) {
    uint64_t now = clock.now_us();
    if (max_runtime_s > 0.0 && static_cast<double>(now - t0) * 1e-6 > max_runtime_s) {
      log("max runtime reached");
      break;
    }
    if (now < hold_until_us) {
      ::usleep(static_cast<useconds_t>(hold_until_us - now));
      now = clock.now_us();
    }
    sim.poll(now);
    inj.service(now);
    if (inj.exit_requested()) {
      log("injected exit: the drive process dies now (no further frame); syncs=" +
          std::to_string(sim.syncs()));
      std::_Exit(4);
    }
    port.flush();
    if (min_sync_gap_us > 0 && sim.syncs() != syncs_seen) {
      syncs_seen = sim.syncs();
      hold_until_us = now + min_sync_gap_us;
    }
    // Lockstep: the next period's RK4 now, while the controller works on
    // the TPDO1s just sent (DriveSim::speculate); its RPDO1s and SYNC queue
    // meanwhile and are read in one go.
    sim.speculate();
    const bool running = sim.state(0) == canopen::DriveState::kOperationEnabled &&
                         sim.state(1) == canopen::DriveState::kOperationEnabled && sim.steps() > 0;
    if (running) was_running = true;
    if (exit_on_stop && was_running && sim.state(0) != canopen::DriveState::kOperationEnabled &&
        sim.state(1) != canopen::DriveState::kOperationEnabled) {
      log("both drives stopped after running: exiting (--exit-on-stop)");
      rc = 3;
      break;
    }
    // A 1 ms poll; frames the kernel pushed back (a real controller's
    // 10-frame queue) are retried sooner (SocketCanPort::wake_by_us).
    if (!port.rx_pending()) {
      const uint64_t t = clock.now_us();
      hal::wait_readable_spin(port.fd(), port.wake_by_us(t, t + 1000), clock, spin_us);
    }
  }
  // The last frames (a quick stop's EMCYs) leave before the socket closes,
  // also when the kernel still pushes back.
  port.drain(clock, 100000);
  char b[400];
  const auto& x = sim.plant().state();
  std::snprintf(b, sizeof b,
                "exit: syncs=%llu steps=%llu (speculated %llu, redone %llu) emcy=%u tx_dropped=%llu "
                "tpdo1_dropped=%llu,%llu tx_would_block=%llu node%u=%s node%u=%s t=%.6f q=[%.6f, %.6f]",
                static_cast<unsigned long long>(sim.syncs()),
                static_cast<unsigned long long>(sim.steps()),
                static_cast<unsigned long long>(sim.speculation_hits()),
                static_cast<unsigned long long>(sim.speculation_misses()), sim.emcy_sent(),
                static_cast<unsigned long long>(sim.tx_dropped()),
                static_cast<unsigned long long>(sim.tpdo1_dropped(0)),
                static_cast<unsigned long long>(sim.tpdo1_dropped(1)),
                static_cast<unsigned long long>(port.would_block_tx()), cfg.node_id[0],
                canopen::to_string(sim.state(0)), cfg.node_id[1], canopen::to_string(sim.state(1)),
                x.t_s, x.q_rad[0], x.q_rad[1]);
  log(b);
  return rc;
}
