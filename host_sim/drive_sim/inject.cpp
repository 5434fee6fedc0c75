#include "inject.hpp"

#include <cstdio>
#include <cstdlib>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/pdo_map.hpp"

namespace ftsmc::drive {

using namespace ftsmc::canopen;

const char* to_string(FaultKind k) {
  switch (k) {
    case FaultKind::kDrop: return "drop";
    case FaultKind::kDelay: return "delay";
    case FaultKind::kDuplicate: return "dup";
    case FaultKind::kWrongDlc: return "dlc";
    case FaultKind::kGarbage: return "garbage";
    case FaultKind::kPositionJump: return "jump";
    case FaultKind::kForeignCobId: return "cobid";
    case FaultKind::kHeartbeatStop: return "hbstop";
    case FaultKind::kEmcy: return "emcy";
    case FaultKind::kReboot: return "reboot";
    case FaultKind::kPreOperational: return "preop";
    case FaultKind::kSdoSilent: return "sdo-silent";
    case FaultKind::kExit: return "exit";
  }
  return "unknown";
}

namespace {

bool parse_i64(const std::string& s, int64_t& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(s.c_str(), &end, 0);  // 0x.. allowed (EMCY codes)
  if (errno != 0 || end == nullptr || *end != '\0') return false;
  v = x;
  return true;
}

struct KindInfo {
  const char* name;
  FaultKind kind;
  int arg;  // 0 none, 1 optional, 2 required
  int64_t lo, hi, dflt;
};

constexpr KindInfo kKinds[] = {
    {"drop", FaultKind::kDrop, 1, 1, 1000000, 1},
    {"delay", FaultKind::kDelay, 2, 1, 1000, 0},
    {"dup", FaultKind::kDuplicate, 0, 0, 0, 0},
    {"dlc", FaultKind::kWrongDlc, 2, 0, 7, 0},
    {"garbage", FaultKind::kGarbage, 0, 0, 0, 0},
    {"jump", FaultKind::kPositionJump, 2, -2147483647ll, 2147483647ll, 0},
    {"cobid", FaultKind::kForeignCobId, 2, 1, 127, 0},
    {"hbstop", FaultKind::kHeartbeatStop, 0, 0, 0, 0},
    {"emcy", FaultKind::kEmcy, 2, 1, 0xFFFF, 0},
    {"reboot", FaultKind::kReboot, 0, 0, 0, 0},
    {"preop", FaultKind::kPreOperational, 0, 0, 0, 0},
    {"sdo-silent", FaultKind::kSdoSilent, 0, 0, 0, 0},
    {"exit", FaultKind::kExit, 0, 0, 0, 0},
};

}  // namespace

bool parse_fault(const std::string& text, FaultSpec& out, std::string& err) {
  std::vector<std::string> f;
  size_t b = 0;
  for (;;) {
    const size_t c = text.find(':', b);
    f.push_back(text.substr(b, c == std::string::npos ? std::string::npos : c - b));
    if (c == std::string::npos) break;
    b = c + 1;
  }
  if (f.size() < 3 || f.size() > 4) {
    err = "'" + text + "': expected NODE:CYCLE:KIND[:ARG]";
    return false;
  }
  int64_t node = 0, cycle = 0;
  if (!parse_i64(f[0], node) || node < 1 || node > 127) {
    err = "'" + text + "': NODE must be 1..127";
    return false;
  }
  if (!parse_i64(f[1], cycle) || cycle < 0 || cycle > (1ll << 24)) {
    err = "'" + text + "': CYCLE must be 0..16777216";
    return false;
  }
  const KindInfo* k = nullptr;
  for (const KindInfo& i : kKinds)
    if (f[2] == i.name) k = &i;
  if (k == nullptr) {
    err = "'" + text + "': unknown KIND '" + f[2] +
          "' (drop delay dup dlc garbage jump cobid hbstop emcy reboot preop sdo-silent exit)";
    return false;
  }
  int64_t arg = k->dflt;
  if (f.size() == 4) {
    if (k->arg == 0) {
      err = "'" + text + "': " + k->name + " takes no argument";
      return false;
    }
    if (!parse_i64(f[3], arg) || arg < k->lo || arg > k->hi) {
      err = "'" + text + "': " + k->name + " argument must be " + std::to_string(k->lo) + ".." +
            std::to_string(k->hi);
      return false;
    }
  } else if (k->arg == 2) {
    err = "'" + text + "': " + k->name + " needs an argument";
    return false;
  }
  if (k->kind == FaultKind::kSdoSilent && cycle != 0) {
    err = "'" + text + "': sdo-silent acts from power-on: CYCLE must be 0";
    return false;
  }
  if (k->kind == FaultKind::kForeignCobId && arg == node) {
    err = "'" + text + "': cobid needs another node's id";
    return false;
  }
  out.node = static_cast<uint8_t>(node);
  out.cycle = static_cast<uint32_t>(cycle);
  out.kind = k->kind;
  out.arg = arg;
  return true;
}

InjectingPort::InjectingPort(hal::CanPortInterface& inner, std::vector<FaultSpec> faults,
                             uint32_t seed, DriveSim::Log log)
    : inner_(inner), faults_(std::move(faults)), rng_(seed == 0 ? 0x9E3779B9u : seed),
      log_(std::move(log)) {
  for (const FaultSpec& s : faults_) {
    if (s.kind == FaultKind::kSdoSilent) {
      sdo_silent_[s.node] = true;
      note(s, "(from power-on)");
    }
  }
}

uint32_t InjectingPort::next_random() {
  rng_ ^= rng_ << 13;  // xorshift32: the same bytes for the same --seed
  rng_ ^= rng_ >> 17;
  rng_ ^= rng_ << 5;
  return rng_;
}

void InjectingPort::note(const FaultSpec& s, const char* what) {
  ++injected_;
  if (!log_) return;
  char b[160];
  std::snprintf(b, sizeof b, "inject node %u cycle %u: %s%s%s", s.node, s.cycle, to_string(s.kind),
                *what ? " " : "", what);
  log_(b);
}

hal::CanStatus InjectingPort::send(const hal::CanFrame& f) {
  if (!f.is_std_data()) return inner_.send(f);
  const uint32_t fc = canopen::function_code(f.id);
  const uint8_t node = canopen::node_of(f.id);
  if (node == 0) return inner_.send(f);
  if (fc == kCobHeartbeat && hb_stopped_[node]) return hal::CanStatus::kOk;  // lost
  if (fc == kCobSdoTx && sdo_silent_[node]) return hal::CanStatus::kOk;
  if (fc == kCobTpdo1) return on_tpdo(f, node);
  return inner_.send(f);
}

hal::CanStatus InjectingPort::on_tpdo(const hal::CanFrame& f, uint8_t node) {
  const uint32_t k = tpdo_count_[node]++;
  // Held frames due now go out first: the late frame precedes the on-time one.
  for (auto it = held_.begin(); it != held_.end();) {
    if (it->node == node && it->release_at == k) {
      inner_.send(it->frame);
      it = held_.erase(it);
    } else {
      ++it;
    }
  }
  hal::CanFrame out = f;
  bool drop = false, twice = false;
  for (const FaultSpec& s : faults_) {
    if (s.node != node) continue;
    const bool now = s.cycle == k;
    switch (s.kind) {
      case FaultKind::kDrop:
        if (k >= s.cycle && k < s.cycle + static_cast<uint32_t>(s.arg)) {
          drop = true;
          if (now) note(s, ("x" + std::to_string(s.arg)).c_str());
        }
        break;
      case FaultKind::kDelay:
        if (now) {
          held_.push_back({node, k + static_cast<uint32_t>(s.arg), f});
          drop = true;
          note(s, ("by " + std::to_string(s.arg) + " cycles").c_str());
        }
        break;
      case FaultKind::kDuplicate:
        if (now) {
          twice = true;
          note(s, "");
        }
        break;
      case FaultKind::kWrongDlc:
        if (now) {
          out.dlc = static_cast<uint8_t>(s.arg);
          note(s, ("DLC " + std::to_string(s.arg)).c_str());
        }
        break;
      case FaultKind::kGarbage:
        if (now) {
          for (uint8_t& b : out.data) b = static_cast<uint8_t>(next_random() >> 24);
          char h[40];
          std::snprintf(h, sizeof h, "%02X%02X%02X%02X%02X%02X%02X%02X", out.data[0], out.data[1],
                        out.data[2], out.data[3], out.data[4], out.data[5], out.data[6], out.data[7]);
          note(s, h);
        }
        break;
      case FaultKind::kPositionJump:
        if (now) {
          const int32_t pos = static_cast<int32_t>(get_u32(&out.data[0]));
          const int64_t moved = static_cast<int64_t>(pos) + s.arg;
          put_u32(&out.data[0], static_cast<uint32_t>(static_cast<int32_t>(moved)));
          note(s, ("by " + std::to_string(s.arg) + " counts").c_str());
        }
        break;
      case FaultKind::kForeignCobId:
        if (now) {
          out.id = cob_id(kCobTpdo1, static_cast<uint8_t>(s.arg));
          note(s, ("as node " + std::to_string(s.arg)).c_str());
        }
        break;
      case FaultKind::kHeartbeatStop:
        if (now) {
          hb_stopped_[node] = true;
          note(s, "");
        }
        break;
      case FaultKind::kEmcy:
      case FaultKind::kReboot:
      case FaultKind::kPreOperational:
      case FaultKind::kExit:
        if (now) {
          pending_.push_back({s.kind, node, s.arg});
          note(s, "");
        }
        break;
      case FaultKind::kSdoSilent:
        break;
    }
  }
  if (drop) return hal::CanStatus::kOk;
  const hal::CanStatus st = inner_.send(out);
  if (twice) inner_.send(out);
  return st;
}

void InjectingPort::service(uint64_t now_us) {
  std::vector<Pending> p;
  p.swap(pending_);
  for (const Pending& e : p) {
    switch (e.kind) {
      case FaultKind::kEmcy: {
        Emcy m;
        m.error_code = static_cast<uint16_t>(e.arg);
        m.error_register = 0x01;
        m.manufacturer[0] = e.node;
        m.manufacturer[1] = 0xEE;  // "injected"
        inner_.send(encode_emcy(e.node, m));
        break;
      }
      case FaultKind::kReboot:
        if (sim_ != nullptr) sim_->inject_reboot(sim_->index_of_node(e.node), now_us);
        break;
      case FaultKind::kPreOperational:
        if (sim_ != nullptr)
          sim_->inject_nmt(sim_->index_of_node(e.node), NmtCommand::kEnterPreOperational, now_us);
        break;
      case FaultKind::kExit:
        exit_ = true;
        break;
      default:
        break;
    }
  }
}

}  // namespace ftsmc::drive
