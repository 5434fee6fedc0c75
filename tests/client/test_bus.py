"""The client's CAN transport (host_sim/client/ftsmc_client/bus.py): the
struct can_frame records the raw SocketCAN socket sends and reads, the
python-can adapter, and that the commands import python-can only when an
"INTERFACE:CHANNEL" bus is asked for (the reason the raw socket exists:
importing python-can costs seconds per command on an emulated host)."""
import os
import subprocess
import sys
import unittest

from client_common import CLIENT_DIR, channel, virtual_bus

from ftsmc_client import bus


class FrameRecords(unittest.TestCase):
    def test_a_standard_frame_is_the_kernels_struct_can_frame(self):
        raw = bus.encode_frame(bus.Frame(0x67F, b"\x40\x01\x20\x01"))
        # can_id 0x67F, len 4, 3 bytes of padding, the data padded to 8.
        self.assertEqual(raw, (0x67F).to_bytes(4, sys.byteorder) + b"\x04\0\0\0" + b"\x40\x01\x20\x01\0\0\0\0")
        f = bus.decode_frame(raw)
        self.assertEqual((f.arbitration_id, f.data, f.is_extended_id, f.is_remote_frame),
                         (0x67F, b"\x40\x01\x20\x01", False, False))

    def test_extended_and_remote_flags_round_trip(self):
        f = bus.decode_frame(bus.encode_frame(bus.Frame(0x1ABCDEF0, b"", is_extended_id=True, is_remote_frame=True)))
        self.assertEqual((f.arbitration_id, f.is_extended_id, f.is_remote_frame, f.data), (0x1ABCDEF0, True, True, b""))
        can_id = int.from_bytes(bus.encode_frame(bus.Frame(0x123, b"", is_extended_id=True))[:4], sys.byteorder)
        self.assertEqual(can_id, 0x123 | bus.CAN_EFF_FLAG)

    def test_an_id_or_length_that_does_not_fit_is_refused(self):
        with self.assertRaises(ValueError):
            bus.encode_frame(bus.Frame(0x800, b""))  # 12 bits in an 11-bit frame
        with self.assertRaises(ValueError):
            bus.encode_frame(bus.Frame(0x20000000, b"", is_extended_id=True))
        with self.assertRaises(ValueError):
            bus.encode_frame(bus.Frame(0x100, bytes(9)))
        bus.encode_frame(bus.Frame(0x7FF, bytes(8)))  # the edges fit

    def test_error_frames_and_fd_records_are_not_frames(self):
        err = bus.CAN_FRAME.pack(bus.CAN_ERR_FLAG | 0x40, 8, bytes(8))
        self.assertIsNone(bus.decode_frame(err))
        self.assertIsNone(bus.decode_frame(bytes(72)))  # struct canfd_frame

    def test_a_dlc_above_8_keeps_the_8_bytes(self):
        f = bus.decode_frame(bus.CAN_FRAME.pack(0x100, 15, bytes(range(8))))
        self.assertEqual(f.data, bytes(range(8)))


class Adapters(unittest.TestCase):
    def test_a_python_can_bus_carries_frames_both_ways(self):
        ch = channel()
        a, b = bus.wrap(virtual_bus(ch)), bus.wrap(virtual_bus(ch))
        try:
            a.send(bus.Frame(0x27F, b"\x01\x02"))
            f = b.recv(1.0)
            self.assertEqual((f.arbitration_id, f.data), (0x27F, b"\x01\x02"))
            self.assertIsNone(b.recv(0))
        finally:
            a.bus.shutdown()
            b.bus.shutdown()

    def test_an_interface_that_does_not_exist_is_a_bus_error(self):
        # On a host without CAN the socket itself fails; with CAN the bind.
        with self.assertRaises(bus.BusError):
            bus.open_bus("ftsmc-no-such-if0")


class Imports(unittest.TestCase):
    def test_the_command_on_a_socketcan_name_does_not_import_python_can(self):
        code = ("import sys; sys.path.insert(0, %r)\n"
                "from ftsmc_client import cli, bus\n"
                "try:\n    bus.open_bus('ftsmc-no-such-if0')\nexcept bus.BusError:\n    pass\n"
                "print('can' in sys.modules)\n"
                "try:\n    bus.open_bus('virtual:ftsmc-import-test')\nexcept bus.BusError:\n    pass\n"
                "print('can' in sys.modules)\n") % CLIENT_DIR
        out = subprocess.run(["/usr/bin/python3", "-c", code], capture_output=True, text=True, check=True,
                             env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1")).stdout.split()
        self.assertEqual(out, ["False", "True"])


if __name__ == "__main__":
    unittest.main()
