"""A CiA 301 SDO client over a CAN bus of bus.py (SocketCAN or python-can): expedited and segmented upload and
download, a timeout per frame, abort frames decoded to SdoAbort.

Frames (client -> server on 0x600 + node, server -> client on 0x580 + node),
byte 0 the command specifier, bytes 1-2 the index (little-endian), byte 3
the sub-index:
  download initiate 0x20 | n << 2 | e << 1 | s  (expedited: 4 - n data bytes
                    in bytes 4..7; segmented: e = 0, s = 1, size in 4..7)
  download segment  t << 4 | n << 1 | c, 7 - n data bytes, c on the last
  upload initiate   0x40, answered 0x40 | n << 2 | e << 1 | s like the download
  upload segment    0x60 | t << 4, answered t << 4 | n << 1 | c with data
  abort             0x80, index, sub, the abort code (UNSIGNED32) in 4..7
The toggle bit t is 0 in the first segment and alternates; a segment
answered with the wrong toggle is aborted with 0x05030000.
"""
import struct
import time

from .bus import BusError, Frame, wrap

# CiA 301 abort codes and their sentences: the codes the controller's
# refusals use (docs/motion.md) and those of the transfer itself.
ABORT_SENTENCES = {
    0x05030000: "toggle bit not alternated",
    0x05040000: "SDO protocol timed out",
    0x05040001: "client/server command specifier not valid or unknown",
    0x05040005: "out of memory",
    0x06010000: "unsupported access to an object",
    0x06010001: "attempt to read a write only object",
    0x06010002: "attempt to write a read only object",
    0x06020000: "object does not exist in the object dictionary",
    0x06040041: "object cannot be mapped to the PDO",
    0x06040043: "general parameter incompatibility",
    0x06060000: "access failed due to a hardware error",
    0x06070010: "data type does not match, length of service parameter does not match",
    0x06070012: "data type does not match, length of service parameter too high",
    0x06070013: "data type does not match, length of service parameter too low",
    0x06090011: "sub-index does not exist",
    0x06090030: "invalid value for parameter",
    0x06090031: "value of parameter written too high",
    0x06090032: "value of parameter written too low",
    0x06090036: "maximum value is less than minimum value",
    0x08000000: "general error",
    0x08000020: "data cannot be transferred or stored to the application",
    0x08000021: "data cannot be transferred or stored to the application because of local control",
    0x08000022: "data cannot be transferred or stored to the application because of the present device state",
}

ABORT_TOGGLE = 0x05030000
ABORT_TIMEOUT = 0x05040000
ABORT_COMMAND = 0x05040001


def abort_sentence(code):
    return ABORT_SENTENCES.get(code, "abort code not known to this client")


class SdoError(Exception):
    """A transfer failed: no answer (SdoTimeout), a bus error or a protocol violation."""


class SdoTimeout(SdoError):
    pass


class SdoAbort(Exception):
    """The server refused the transfer: code is the CiA 301 abort code."""

    def __init__(self, code, index, sub):
        self.code = code
        self.index = index
        self.sub = sub
        self.sentence = abort_sentence(code)
        super().__init__("0x%04X:%d refused: 0x%08X %s" % (index, sub, code, self.sentence))


class SdoClient:
    def __init__(self, bus, node, timeout_s=0.5):
        if not 1 <= node <= 127:
            raise ValueError("node id %d is not in 1..127" % node)
        self.bus = wrap(bus)
        self.node = node
        self.timeout_s = timeout_s
        self.tx_id = 0x600 + node
        self.rx_id = 0x580 + node

    # -- framing ------------------------------------------------------------
    def _send(self, data):
        try:
            self.bus.send(Frame(self.tx_id, bytes(data).ljust(8, b"\0")))
        except BusError as e:
            raise SdoError("bus error on send: %s" % e) from None

    def _abort(self, index, sub, code):
        self._send(bytes([0x80]) + struct.pack("<HB", index, sub) + struct.pack("<I", code))

    def _receive(self, index, sub):
        deadline = time.monotonic() + self.timeout_s
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                self._abort(index, sub, ABORT_TIMEOUT)
                raise SdoTimeout("no SDO answer from node %d for 0x%04X:%d within %.3f s" % (
                    self.node, index, sub, self.timeout_s))
            try:
                msg = self.bus.recv(left)
            except BusError as e:
                raise SdoError("bus error on receive: %s" % e) from None
            if msg is None or msg.arbitration_id != self.rx_id or msg.is_extended_id or msg.is_remote_frame:
                continue
            d = bytes(msg.data)
            if len(d) != 8:
                self._abort(index, sub, ABORT_COMMAND)
                raise SdoError("SDO answer of %d bytes (CiA 301: 8)" % len(d))
            if d[0] == 0x80:
                ai, asub = struct.unpack_from("<HB", d, 1)
                raise SdoAbort(struct.unpack_from("<I", d, 4)[0], ai, asub)
            return d

    def _check_mux(self, d, index, sub):
        if struct.unpack_from("<HB", d, 1) != (index, sub):
            self._abort(index, sub, ABORT_COMMAND)
            raise SdoError("SDO answer for 0x%04X:%d, asked 0x%04X:%d" % (
                struct.unpack_from("<H", d, 1)[0], d[3], index, sub))

    def _drain(self):
        while True:
            try:
                if self.bus.recv(0) is None:
                    return
            except BusError:
                return

    # -- transfers ----------------------------------------------------------
    def upload(self, index, sub):
        """The object's bytes (expedited or segmented, as the server answers)."""
        self._drain()
        self._send(bytes([0x40]) + struct.pack("<HB", index, sub))
        d = self._receive(index, sub)
        if d[0] & 0xE0 != 0x40:
            self._abort(index, sub, ABORT_COMMAND)
            raise SdoError("upload answered with command 0x%02X" % d[0])
        self._check_mux(d, index, sub)
        e, s, n = (d[0] >> 1) & 1, d[0] & 1, (d[0] >> 2) & 3
        if e:
            return d[4:8 - n] if s else d[4:8]
        size = struct.unpack_from("<I", d, 4)[0] if s else None
        out = bytearray()
        toggle = 0
        while True:
            self._send(bytes([0x60 | toggle << 4]))
            d = self._receive(index, sub)
            if d[0] & 0xE0 != 0x00:
                self._abort(index, sub, ABORT_COMMAND)
                raise SdoError("upload segment answered with command 0x%02X" % d[0])
            if (d[0] >> 4) & 1 != toggle:
                self._abort(index, sub, ABORT_TOGGLE)
                raise SdoError("upload segment with toggle %d, expected %d" % ((d[0] >> 4) & 1, toggle))
            out += d[1:8 - ((d[0] >> 1) & 7)]
            if d[0] & 1:
                break
            toggle ^= 1
        if size is not None and len(out) != size:
            raise SdoError("segmented upload of %d bytes, announced %d" % (len(out), size))
        return bytes(out)

    def download(self, index, sub, data):
        """Writes the bytes: expedited up to 4 bytes, segmented above."""
        data = bytes(data)
        self._drain()
        mux = struct.pack("<HB", index, sub)
        if 0 < len(data) <= 4:
            self._send(bytes([0x23 | (4 - len(data)) << 2]) + mux + data.ljust(4, b"\0"))
            d = self._receive(index, sub)
            if d[0] != 0x60:
                self._abort(index, sub, ABORT_COMMAND)
                raise SdoError("download answered with command 0x%02X" % d[0])
            self._check_mux(d, index, sub)
            return
        self._send(bytes([0x21]) + mux + struct.pack("<I", len(data)))
        d = self._receive(index, sub)
        if d[0] != 0x60:
            self._abort(index, sub, ABORT_COMMAND)
            raise SdoError("download answered with command 0x%02X" % d[0])
        self._check_mux(d, index, sub)
        toggle = 0
        for pos in range(0, max(len(data), 1), 7):
            chunk = data[pos:pos + 7]
            last = pos + 7 >= len(data)
            self._send(bytes([toggle << 4 | (7 - len(chunk)) << 1 | int(last)]) + chunk.ljust(7, b"\0"))
            d = self._receive(index, sub)
            if d[0] & 0xE0 != 0x20:
                self._abort(index, sub, ABORT_COMMAND)
                raise SdoError("download segment answered with command 0x%02X" % d[0])
            if (d[0] >> 4) & 1 != toggle:
                self._abort(index, sub, ABORT_TOGGLE)
                raise SdoError("download segment answered with toggle %d, expected %d" % ((d[0] >> 4) & 1, toggle))
            toggle ^= 1
