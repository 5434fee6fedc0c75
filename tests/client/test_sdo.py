"""The SDO client (host_sim/client/ftsmc_client/sdo.py) against an in-test
CiA 301 SDO responder (sdo_responder.py) on python-can's virtual interface:
the exact frames of expedited and segmented transfers, the toggle bit,
abort decoding and the timeout. The responder is a double of the framing,
not of the controller."""
import struct
import time
import unittest

from client_common import FIXTURE_EDS, channel, virtual_bus

from ftsmc_client import Controller, Eds, EdsError, SdoAbort, SdoError, SdoTimeout
from sdo_responder import Responder

EDS = Eds.load(FIXTURE_EDS)


class Rig:
    def __init__(self):
        ch = channel()
        self.server_bus = virtual_bus(ch)
        self.client_bus = virtual_bus(ch)
        self.resp = Responder(self.server_bus, EDS)
        self.ctl = Controller(self.client_bus, eds=EDS, timeout_s=1.0)

    def __enter__(self):
        self.resp.__enter__()
        return self

    def __exit__(self, *exc):
        self.resp.__exit__()
        self.server_bus.shutdown()
        self.client_bus.shutdown()


def last_frame(resp, want, timeout_s=1.0):
    """The responder's last received frame once it is want (it runs in its own
    thread), or after timeout_s what it is then."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and (not resp.received or resp.received[-1] != want):
        time.sleep(0.005)
    return resp.received[-1]


class Expedited(unittest.TestCase):
    # Catches: a wrong command specifier or size bits, the index big-endian.
    def test_an_unsigned16_is_uploaded_with_one_request_of_the_index_and_sub_index(self):
        with Rig() as r:
            r.resp.set("command.controlword", 0x0102)
            self.assertEqual(r.ctl.get("command.controlword"), 0x0102)
            self.assertEqual(r.resp.received, [bytes([0x40, 0x00, 0x20, 0x01, 0, 0, 0, 0])])

    # Catches: REAL32 sent big-endian, or the size bits n wrong (0x23: 4 bytes).
    def test_a_real32_is_downloaded_expedited_little_endian(self):
        with Rig() as r:
            r.ctl.set("command.target-q1-rad", 1.5)
            r.ctl.set("command.controlword", 2)
            self.assertEqual(r.resp.received, [bytes([0x23, 0x00, 0x20, 0x02]) + bytes.fromhex("0000c03f"),
                                               bytes([0x2B, 0x00, 0x20, 0x01, 0x02, 0x00, 0, 0])])
            self.assertEqual(r.ctl.get("command.target-q1-rad"), 1.5)


class Segmented(unittest.TestCase):
    # Catches: the toggle bit not alternated (the responder aborts 0x05030000),
    # the last segment's unused-byte count ignored.
    def test_a_string_of_16_bytes_is_uploaded_in_three_segments_with_alternating_toggle(self):
        with Rig() as r:
            self.assertEqual(r.ctl.get("manufacturer-device-name"), "ftsmc-controller")
            self.assertEqual([f[0] for f in r.resp.received], [0x40, 0x60, 0x70, 0x60])

    # Catches: the toggle not alternated, c (last) or n (unused bytes) wrong.
    def test_an_8_byte_object_is_downloaded_in_two_segments(self):
        with Rig() as r:
            data = bytes(range(1, 9))
            r.ctl.sdo.download(0x2FF0, 0, data)
            self.assertEqual(r.resp.received, [
                bytes([0x21, 0xF0, 0x2F, 0x00, 8, 0, 0, 0]),
                bytes([0x00]) + data[:7],
                bytes([0x10 | 6 << 1 | 1, data[7], 0, 0, 0, 0, 0, 0])])
            self.assertEqual(r.resp.writes, [(0x2FF0, 0, data)])

    # Catches: a server's segment of the wrong toggle accepted as data.
    def test_an_upload_segment_with_the_wrong_toggle_is_aborted_with_0x05030000(self):
        with Rig() as r:
            r.resp.flip_upload_toggle = True
            with self.assertRaisesRegex(SdoError, "toggle"):
                r.ctl.get("manufacturer-device-name")
            want = bytes([0x80, 0x08, 0x10, 0x00]) + struct.pack("<I", 0x05030000)
            self.assertEqual(last_frame(r.resp, want), want)


class Aborts(unittest.TestCase):
    # Catches: the abort code read big-endian or from the wrong bytes, a
    # sentence from another code, an abort taken as success.
    def test_an_abort_is_raised_with_its_cia301_code_and_sentence(self):
        with Rig() as r:
            r.resp.on_write = lambda i, s, d: 0x06090031
            with self.assertRaises(SdoAbort) as cm:
                r.ctl.set("limits.torque-limit-nm", 80.0)
            e = cm.exception
            self.assertEqual((e.code, e.index, e.sub), (0x06090031, 0x2101, 7))
            self.assertEqual(e.sentence, "value of parameter written too high")
            with self.assertRaises(SdoAbort) as cm:
                r.ctl.sdo.upload(0x2FF0, 0)  # write-only
            self.assertEqual((cm.exception.code, cm.exception.sentence),
                             (0x06010001, "attempt to read a write only object"))

    # Catches: an abort in place of the last segment's answer ignored.
    def test_an_abort_of_the_last_segment_of_a_download_is_raised(self):
        with Rig() as r:
            r.resp.on_write = lambda i, s, d: 0x08000020
            with self.assertRaises(SdoAbort) as cm:
                r.ctl.sdo.download(0x2FF0, 0, bytes(8))
            self.assertEqual(cm.exception.code, 0x08000020)


class Timeouts(unittest.TestCase):
    # Catches: waiting forever, or no abort 0x05040000 sent to the server.
    def test_no_answer_raises_sdo_timeout_and_aborts_the_transfer(self):
        with Rig() as r:
            r.resp.silent = True
            with self.assertRaises(SdoTimeout):
                r.ctl.get("motion-status.statusword")
            want = bytes([0x80, 0x01, 0x20, 0x01]) + struct.pack("<I", 0x05040000)
            self.assertEqual(last_frame(r.resp, want), want)

    # Catches: an unknown name or a read-only object sent to the bus.
    def test_an_unknown_name_and_a_write_to_a_read_only_object_fail_before_the_bus(self):
        with Rig() as r:
            with self.assertRaises(EdsError):
                r.ctl.get("no-such-object")
            with self.assertRaisesRegex(EdsError, "not writable"):
                r.ctl.set("motion-status.statusword", 1)
            with self.assertRaisesRegex(EdsError, "outside the EDS range"):
                r.ctl.set("command.controlword", 6)
            self.assertEqual(r.resp.received, [])


if __name__ == "__main__":
    unittest.main()
