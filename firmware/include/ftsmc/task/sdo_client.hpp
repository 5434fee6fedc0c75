// SDO client (CiA 301 expedited transfers): one transfer outstanding at a
// time, matched to its answer by node, index and sub-index. It builds the
// request frame and classifies the answer; sending and timeouts' meaning
// belong to the caller.
#pragma once

#include <cstdint>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/hal/can.hpp"

namespace ftsmc::task {

struct SdoRequest {
  bool write = false;
  uint16_t index = 0;
  uint8_t sub = 0;
  uint32_t value = 0;  // write: the value
  uint8_t size = 0;    // write: 1, 2 or 4 bytes
};

// Numbered, never renumbered.
enum class SdoResult : uint8_t {
  kIgnored = 0,      // not the answer to the outstanding transfer (none open, other node, stale, undecodable)
  kDone = 1,         // confirmed; value = the uploaded value (reads) or 0 (writes)
  kAborted = 2,      // the server aborted; value = its abort code
  kWrongKind = 3,    // a download confirmation for an upload or vice versa; value = kSdoAbortCommand
};

class SdoClient {
 public:
  // Opens a transfer to `node` and returns the request frame to send.
  hal::CanFrame begin(uint8_t node, const SdoRequest& r, uint64_t now_us) {
    busy_ = true;
    node_ = node;
    write_ = r.write;
    index_ = r.index;
    sub_ = r.sub;
    sent_us_ = now_us;
    return r.write ? canopen::encode_sdo_download(node, r.index, r.sub, r.value, r.size)
                   : canopen::encode_sdo_upload_request(node, r.index, r.sub);
  }

  // Classifies a frame from the SDO server COB-ID of `node`.
  SdoResult on_response(const hal::CanFrame& f, uint8_t node, uint32_t& value) {
    if (!busy_ || node != node_) return SdoResult::kIgnored;
    canopen::SdoMessage m;
    if (canopen::decode_sdo_response(f, node, m) != canopen::DecodeStatus::kOk) return SdoResult::kIgnored;
    if (m.index != index_ || m.subindex != sub_) return SdoResult::kIgnored;  // stale answer
    busy_ = false;
    if (m.kind == canopen::SdoKind::kAbort) {
      value = m.value;
      return SdoResult::kAborted;
    }
    if ((m.kind == canopen::SdoKind::kDownload) != write_) {
      value = canopen::kSdoAbortCommand;
      return SdoResult::kWrongKind;
    }
    value = m.value;
    return SdoResult::kDone;
  }

  // True once when the outstanding transfer has waited longer than
  // timeout_us; the transfer is then closed.
  bool expire(uint64_t now_us, uint64_t timeout_us) {
    if (!busy_ || now_us - sent_us_ <= timeout_us) return false;
    busy_ = false;
    return true;
  }

  bool busy() const { return busy_; }
  uint8_t node() const { return node_; }
  uint16_t index() const { return index_; }

 private:
  bool busy_ = false;
  bool write_ = false;
  uint8_t node_ = 0;
  uint8_t sub_ = 0;
  uint16_t index_ = 0;
  uint64_t sent_us_ = 0;
};

}  // namespace ftsmc::task
