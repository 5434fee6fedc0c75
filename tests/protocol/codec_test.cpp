#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ftsmc/canopen/bus_load.hpp"
#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/cia402.hpp"
#include "ftsmc/canopen/pdo_map.hpp"
#include "ftsmc/law.hpp"

using namespace ftsmc;
using namespace ftsmc::canopen;

TEST(Codec, NmtRoundTripsEveryCommand) {
  for (NmtCommand c : {NmtCommand::kStart, NmtCommand::kStop, NmtCommand::kEnterPreOperational,
                       NmtCommand::kResetNode, NmtCommand::kResetCommunication}) {
    const CanFrame f = encode_nmt(c, 5);
    EXPECT_EQ(f.id, 0x000u);
    EXPECT_EQ(f.dlc, 2);
    NmtCommand out{};
    uint8_t node = 0;
    ASSERT_EQ(decode_nmt(f, out, node), DecodeStatus::kOk);
    EXPECT_EQ(out, c);
    EXPECT_EQ(node, 5);
  }
}

TEST(Codec, NmtWithShortDlcOrUnknownCommandIsRejected) {
  CanFrame f = encode_nmt(NmtCommand::kStart, 1);
  NmtCommand c{};
  uint8_t node = 0;
  f.dlc = 1;
  EXPECT_EQ(decode_nmt(f, c, node), DecodeStatus::kWrongDlc);
  f = encode_nmt(NmtCommand::kStart, 1);
  f.data[0] = 0x03;
  EXPECT_EQ(decode_nmt(f, c, node), DecodeStatus::kBadValue);
  f = encode_nmt(NmtCommand::kStart, 200);
  EXPECT_EQ(decode_nmt(f, c, node), DecodeStatus::kBadValue);
  f = encode_nmt(NmtCommand::kStart, 1);
  f.flags = hal::kCanFlagRtr;
  EXPECT_EQ(decode_nmt(f, c, node), DecodeStatus::kBadFlags);
}

TEST(Codec, SyncIsAnEmptyFrameAt0x080) {
  const CanFrame f = encode_sync();
  EXPECT_EQ(f.id, 0x080u);
  EXPECT_EQ(f.dlc, 0);
  EXPECT_EQ(decode_sync(f), DecodeStatus::kOk);
  CanFrame g = f;
  g.dlc = 1;
  EXPECT_EQ(decode_sync(g), DecodeStatus::kWrongDlc);
  g = f;
  g.id = 0x081;
  EXPECT_EQ(decode_sync(g), DecodeStatus::kWrongId);
}

TEST(Codec, HeartbeatCarriesNodeAndState) {
  const CanFrame f = encode_heartbeat(2, NmtState::kOperational);
  EXPECT_EQ(f.id, 0x702u);
  uint8_t node = 0;
  NmtState st{};
  ASSERT_EQ(decode_heartbeat(f, node, st), DecodeStatus::kOk);
  EXPECT_EQ(node, 2);
  EXPECT_EQ(st, NmtState::kOperational);
  CanFrame bad = f;
  bad.data[0] = 0x06;
  EXPECT_EQ(decode_heartbeat(bad, node, st), DecodeStatus::kBadValue);
  bad = f;
  bad.dlc = 0;
  EXPECT_EQ(decode_heartbeat(bad, node, st), DecodeStatus::kWrongDlc);
  bad = f;
  bad.id = 0x700;  // node 0 does not exist
  EXPECT_EQ(decode_heartbeat(bad, node, st), DecodeStatus::kWrongId);
}

TEST(Codec, EmcyRoundTripsCodeRegisterAndManufacturerBytes) {
  Emcy e;
  e.error_code = kEmcyRpdoTimeout;
  e.error_register = 0x11;
  e.manufacturer[0] = 1;
  e.manufacturer[4] = 0xAB;
  const CanFrame f = encode_emcy(1, e);
  EXPECT_EQ(f.id, 0x081u);
  uint8_t node = 0;
  Emcy out;
  ASSERT_EQ(decode_emcy(f, node, out), DecodeStatus::kOk);
  EXPECT_EQ(node, 1);
  EXPECT_EQ(out.error_code, kEmcyRpdoTimeout);
  EXPECT_EQ(out.error_register, 0x11);
  EXPECT_EQ(out.manufacturer[4], 0xAB);
  CanFrame s = f;
  s.dlc = 7;
  EXPECT_EQ(decode_emcy(s, node, out), DecodeStatus::kWrongDlc);
  EXPECT_EQ(decode_emcy(encode_sync(), node, out), DecodeStatus::kWrongId);
}

TEST(Codec, SdoDownloadRoundTripsEverySize) {
  for (uint8_t size = 1; size <= 4; ++size) {
    const CanFrame f = encode_sdo_download(3, 0x6060, 0, 0xDEADBEEF, size);
    EXPECT_EQ(f.id, 0x603u);
    SdoMessage m;
    ASSERT_EQ(decode_sdo_request(f, 3, m), DecodeStatus::kOk);
    EXPECT_EQ(m.kind, SdoKind::kDownload);
    EXPECT_EQ(m.index, 0x6060);
    EXPECT_EQ(m.size, size);
    const uint32_t mask = size == 4 ? 0xFFFFFFFFu : ((1u << (8 * size)) - 1u);
    EXPECT_EQ(m.value, 0xDEADBEEFu & mask);
  }
  // The command bytes of CiA 301: 0x2F, 0x2B, 0x27, 0x23.
  EXPECT_EQ(encode_sdo_download(1, 0x6060, 0, 10, 1).data[0], 0x2F);
  EXPECT_EQ(encode_sdo_download(1, 0x6040, 0, 6, 2).data[0], 0x2B);
  EXPECT_EQ(encode_sdo_download(1, 0x1000, 0, 6, 4).data[0], 0x23);
  EXPECT_EQ(encode_sdo_upload_request(1, 0x6041, 0).data[0], 0x40);
}

TEST(Codec, SdoUploadResponseAndAbortDecodeOnTheClient) {
  SdoMessage m;
  ASSERT_EQ(decode_sdo_response(encode_sdo_upload_response(2, 0x6041, 0, 0x0237, 2), 2, m),
            DecodeStatus::kOk);
  EXPECT_EQ(m.kind, SdoKind::kUpload);
  EXPECT_EQ(m.value, 0x0237u);
  EXPECT_EQ(m.size, 2);
  ASSERT_EQ(decode_sdo_response(encode_sdo_download_response(2, 0x6040, 0), 2, m), DecodeStatus::kOk);
  EXPECT_EQ(m.kind, SdoKind::kDownload);
  ASSERT_EQ(decode_sdo_response(encode_sdo_abort(2, kCobSdoTx, 0x6060, 0, kSdoAbortRange), 2, m),
            DecodeStatus::kOk);
  EXPECT_EQ(m.kind, SdoKind::kAbort);
  EXPECT_EQ(m.value, kSdoAbortRange);
  // A response from another node is not ours.
  EXPECT_EQ(decode_sdo_response(encode_sdo_download_response(1, 0x6040, 0), 2, m),
            DecodeStatus::kWrongId);
}

TEST(Codec, SegmentedAndShortSdoRequestsAreRefusedNotMisread) {
  CanFrame f = encode_sdo_download(1, 0x6040, 0, 6, 2);
  f.data[0] = 0x21;  // initiate download, segmented (e = 0)
  SdoMessage m;
  EXPECT_EQ(decode_sdo_request(f, 1, m), DecodeStatus::kUnsupported);
  f.data[0] = 0xC0;  // block download
  EXPECT_EQ(decode_sdo_request(f, 1, m), DecodeStatus::kUnsupported);
  f = encode_sdo_download(1, 0x6040, 0, 6, 2);
  f.dlc = 5;
  EXPECT_EQ(decode_sdo_request(f, 1, m), DecodeStatus::kWrongDlc);
}

TEST(Codec, FeedbackPdoRoundTripsExtremeValues) {
  for (int32_t v : {0, 1, -1, INT32_MAX, INT32_MIN, 123456789}) {
    FeedbackPdo p{v, v == INT32_MIN ? INT32_MAX : -v};  // -INT32_MIN overflows (UB)
    const CanFrame f = encode_tpdo1(1, p);
    EXPECT_EQ(f.id, 0x181u);
    EXPECT_EQ(f.dlc, 8);
    FeedbackPdo out;
    ASSERT_EQ(decode_tpdo1(f, 1, out), DecodeStatus::kOk);
    EXPECT_EQ(out.position_counts, p.position_counts);
    EXPECT_EQ(out.velocity_raw, p.velocity_raw);
  }
}

TEST(Codec, FeedbackPdoWithShortDlcOrWrongNodeIsRejected) {
  CanFrame f = encode_tpdo1(1, {100, 200});
  FeedbackPdo out{7, 7};
  f.dlc = 4;
  EXPECT_EQ(decode_tpdo1(f, 1, out), DecodeStatus::kWrongDlc);
  EXPECT_EQ(out.position_counts, 7);  // untouched on failure
  EXPECT_EQ(decode_tpdo1(encode_tpdo1(2, {1, 2}), 1, out), DecodeStatus::kWrongId);
  f = encode_tpdo1(1, {100, 200});
  f.flags = hal::kCanFlagExtended;
  EXPECT_EQ(decode_tpdo1(f, 1, out), DecodeStatus::kBadFlags);
}

TEST(Codec, CommandPdoRoundTripsTorqueAndControlword) {
  const CanFrame f = encode_rpdo1(2, {-32768, kCwEnableOperation});
  EXPECT_EQ(f.id, 0x202u);
  EXPECT_EQ(f.dlc, 4);
  CommandPdo out;
  ASSERT_EQ(decode_rpdo1(f, 2, out), DecodeStatus::kOk);
  EXPECT_EQ(out.torque_raw, -32768);
  EXPECT_EQ(out.controlword, kCwEnableOperation);
  CanFrame s = f;
  s.dlc = 2;
  EXPECT_EQ(decode_rpdo1(s, 2, out), DecodeStatus::kWrongDlc);
}

// Catches: the waypoint's fields in another order, width or byte order, a
// sign lost on q, the range edges refused or let through (t <= 1000 s is
// accepted, one microsecond more is kBadValue), a frame of another length,
// node or kind decoded, and a refused frame that writes the output.
TEST(Codec, WaypointPdoRoundTripsAndRefusesMalformedFramesWithTheirStatus) {
  const WaypointPdo edges[] = {{0u, {0, 0}},
                               {kWaypointMaxT_us, {-32768, 32767}},
                               {1234567u, {-1, 1}},
                               {20000u, {8192, -8192}}};
  for (const WaypointPdo& p : edges) {
    const CanFrame f = encode_waypoint_rpdo(127, p);
    EXPECT_EQ(f.id, 0x27Fu);
    EXPECT_EQ(f.dlc, 8);
    EXPECT_EQ(get_u32(&f.data[0]), p.t_us);  // t first, little-endian, then q1, q2
    EXPECT_EQ(static_cast<int16_t>(get_u16(&f.data[4])), p.q_raw[0]);
    WaypointPdo out{7u, {7, 7}};
    ASSERT_EQ(decode_waypoint_rpdo(f, 127, out), DecodeStatus::kOk);
    EXPECT_EQ(out.t_us, p.t_us);
    EXPECT_EQ(out.q_raw[0], p.q_raw[0]);
    EXPECT_EQ(out.q_raw[1], p.q_raw[1]);
  }
  // 2^-13 rad: the int16 range is [-4, 4) rad.
  EXPECT_EQ(-32768.0f * kWaypointQLsb_rad, -4.0f);
  EXPECT_LT(32767.0f * kWaypointQLsb_rad, 4.0f);
  EXPECT_EQ(static_cast<float>(kWaypointMaxT_us) * 1e-6f, law::kMaxTf_s);
  const WaypointPdo untouched{7u, {7, 7}};
  WaypointPdo out = untouched;
  CanFrame f = encode_waypoint_rpdo(127, {kWaypointMaxT_us + 1u, {0, 0}});
  EXPECT_EQ(decode_waypoint_rpdo(f, 127, out), DecodeStatus::kBadValue);
  f = encode_waypoint_rpdo(127, {0xFFFFFFFFu, {0, 0}});
  EXPECT_EQ(decode_waypoint_rpdo(f, 127, out), DecodeStatus::kBadValue);
  for (uint8_t dlc : {0, 4, 7}) {
    f = encode_waypoint_rpdo(127, {100u, {1, 2}});
    f.dlc = dlc;
    EXPECT_EQ(decode_waypoint_rpdo(f, 127, out), DecodeStatus::kWrongDlc) << int(dlc);
  }
  f = encode_waypoint_rpdo(127, {100u, {1, 2}});
  f.flags = hal::kCanFlagRtr;
  EXPECT_EQ(decode_waypoint_rpdo(f, 127, out), DecodeStatus::kBadFlags);
  EXPECT_EQ(decode_waypoint_rpdo(encode_waypoint_rpdo(126, {100u, {1, 2}}), 127, out), DecodeStatus::kWrongId);
  EXPECT_EQ(out.t_us, untouched.t_us);
  EXPECT_EQ(out.q_raw[0], untouched.q_raw[0]);
  EXPECT_EQ(out.q_raw[1], untouched.q_raw[1]);
}

TEST(Codec, NonFiniteTorqueEncodesAsZeroAndReportsIt) {
  int16_t raw = 99;
  EXPECT_FALSE(torque_to_raw(std::numeric_limits<float>::quiet_NaN(), kDefaultWireUnits, raw));
  EXPECT_EQ(raw, 0);
  raw = 99;
  EXPECT_FALSE(torque_to_raw(std::numeric_limits<float>::infinity(), kDefaultWireUnits, raw));
  EXPECT_EQ(raw, 0);
}

TEST(Codec, TorqueSaturatesAtTheInt16WireRange) {
  int16_t raw = 0;
  EXPECT_TRUE(torque_to_raw(1e30f, kDefaultWireUnits, raw));
  EXPECT_EQ(raw, INT16_MAX);
  EXPECT_TRUE(torque_to_raw(-1e30f, kDefaultWireUnits, raw));
  EXPECT_EQ(raw, INT16_MIN);
  EXPECT_TRUE(torque_to_raw(1.234f, kDefaultWireUnits, raw));
  EXPECT_EQ(raw, 123);
  EXPECT_TRUE(torque_to_raw(-0.005f, kDefaultWireUnits, raw));  // half LSB rounds away from 0
  EXPECT_EQ(raw, -1);
}

TEST(Codec, PositionDecodesWithTheEncoderResolution) {
  EXPECT_FLOAT_EQ(position_rad(65536 / 4, kDefaultWireUnits), 1.5707963f);
  EXPECT_FLOAT_EQ(velocity_radps(-12345, kDefaultWireUnits), -1.2345f);
  EXPECT_TRUE(std::isfinite(position_rad(INT32_MIN, kDefaultWireUnits)));
}

TEST(BusLoad, WorstCaseFrameBitsFollowTheStuffingFormula) {
  EXPECT_EQ(worst_case_frame_bits(0), 55u);
  EXPECT_EQ(worst_case_frame_bits(2), 75u);
  EXPECT_EQ(worst_case_frame_bits(4), 95u);
  EXPECT_EQ(worst_case_frame_bits(8), 135u);
}

TEST(BusLoad, PerCycleFrameSetStaysUnderSeventyPercentAtOneKilohertz) {
  const float load = bus_load_percent(2, 1000, 1000000);
  std::printf("worst-case bus load: %u bit/cycle, %.1f %% at 1 kHz, 1 Mbit/s\n", cycle_bits(2),
              static_cast<double>(load));
  EXPECT_LT(load, 70.0f);
  EXPECT_NEAR(load, 66.5f, 1e-3f);  // SYNC + 2 x (TPDO1 + TPDO2 + RPDO1)
}

TEST(Codec, Tpdo2CarriesTheStatuswordInTwoBytes) {
  const CanFrame f = encode_tpdo2(3, 0x0237);
  EXPECT_EQ(f.id, 0x283u);
  EXPECT_EQ(f.dlc, 2);
  uint16_t sw = 0;
  ASSERT_EQ(decode_tpdo2(f, 3, sw), DecodeStatus::kOk);
  EXPECT_EQ(sw, 0x0237);
  EXPECT_EQ(decode_tpdo2(f, 4, sw), DecodeStatus::kWrongId);
  CanFrame g = f;
  g.dlc = 3;
  EXPECT_EQ(decode_tpdo2(g, 3, sw), DecodeStatus::kWrongDlc);
}

TEST(Codec, SyncWithOrWithoutCounterByteDecodes) {
  uint8_t c = 99;
  ASSERT_EQ(decode_sync_any(encode_sync(), c), DecodeStatus::kOk);
  EXPECT_EQ(c, 0);
  CanFrame f = encode_sync();
  f.dlc = 1;
  f.data[0] = 7;
  ASSERT_EQ(decode_sync_any(f, c), DecodeStatus::kOk);
  EXPECT_EQ(c, 7);
  f.data[0] = 0;
  EXPECT_EQ(decode_sync_any(f, c), DecodeStatus::kBadValue);
  f.dlc = 2;
  EXPECT_EQ(decode_sync_any(f, c), DecodeStatus::kWrongDlc);
  EXPECT_EQ(decode_sync(f), DecodeStatus::kWrongDlc);
}
