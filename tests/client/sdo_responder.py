"""A CiA 301 SDO server on a python-can bus, for the client's tests.

It is a test double of the SDO framing (expedited and segmented upload and
download, the toggle bit, abort frames), serving a dictionary of byte
strings whose types and access come from an EDS. It is not a model of the
controller: the motion state changes that a test needs are written by the
test through on_write. The controller itself is tested against the client
in the HIL rig once it serves these objects.
"""
import struct
import threading
import time

import can

from ftsmc_client.eds import pack, size_of  # noqa: E402


class Responder:
    def __init__(self, bus, eds, node=127):
        self.bus = bus
        self.node = node
        self.eds = eds
        self.values = {}
        for o in eds.objects:
            if o.default is not None:
                self.values[(o.index, o.sub)] = pack(o.data_type, o.default_value(node))
            elif o.data_type is not None and size_of(o.data_type) is not None:
                self.values[(o.index, o.sub)] = bytes(size_of(o.data_type))
        self.received = []      # every request frame's 8 bytes, in order
        self.received_at = []   # (time.monotonic() at its receipt, frame)
        self.writes = []        # (index, sub, bytes) of every completed download
        self.on_write = None    # f(index, sub, data) -> abort code or None (then stored)
        self.on_pdo = {}        # COB-ID -> f(data): frames other than SDO requests (the waypoint RPDO)
        self.silent = False     # answer nothing (a node that is not there)
        self.flip_upload_toggle = False  # answer upload segments with the wrong toggle
        self._seg = None        # the transfer in progress
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join(2)

    def set(self, name, value):
        o = self.eds.find(name)
        self.values[(o.index, o.sub)] = pack(o.data_type, value)

    def _send(self, data):
        self.bus.send(can.Message(arbitration_id=0x580 + self.node, data=bytes(data).ljust(8, b"\0"),
                                  is_extended_id=False))

    def _abort(self, index, sub, code):
        self._seg = None
        self._send(bytes([0x80]) + struct.pack("<HBI", index, sub, code))

    def _run(self):
        while not self._stop.is_set():
            msg = self.bus.recv(0.05)
            if msg is not None and msg.arbitration_id in self.on_pdo:
                self.on_pdo[msg.arbitration_id](bytes(msg.data))
                continue
            if msg is None or msg.arbitration_id != 0x600 + self.node:
                continue
            d = bytes(msg.data)
            self.received_at.append((time.monotonic(), d))
            self.received.append(d)
            if self.silent:
                continue
            self._handle(d)

    def _handle(self, d):
        cs = d[0] >> 5
        if d[0] == 0x80:
            self._seg = None
            return
        if cs in (1, 2):
            index, sub = struct.unpack_from("<HB", d, 1)
            o = self.eds.at(index, sub)
            if o is None:
                return self._abort(index, sub, 0x06020000)
            if cs == 2:
                if not o.readable:
                    return self._abort(index, sub, 0x06010001)
                data = self.values.get((index, sub), b"")
                if len(data) <= 4 and len(data) > 0:
                    return self._send(bytes([0x43 | (4 - len(data)) << 2]) + d[1:4] + data.ljust(4, b"\0"))
                self._seg = ("up", index, sub, data, 0, 0)
                return self._send(bytes([0x41]) + d[1:4] + struct.pack("<I", len(data)))
            if not o.writable:
                return self._abort(index, sub, 0x06010002)
            if d[0] & 0x02:  # expedited
                n = (d[0] >> 2) & 3 if d[0] & 1 else 0
                return self._complete(index, sub, d[4:8 - n], d[1:4])
            self._seg = ("down", index, sub, bytearray(), 0, struct.unpack_from("<I", d, 4)[0])
            return self._send(bytes([0x60]) + d[1:4])
        if cs == 3 and self._seg and self._seg[0] == "up":
            _, index, sub, data, pos, toggle = self._seg
            t = (d[0] >> 4) & 1
            if t != toggle:
                return self._abort(index, sub, 0x05030000)
            chunk = data[pos:pos + 7]
            last = pos + 7 >= len(data)
            sent_t = toggle ^ 1 if self.flip_upload_toggle else toggle
            self._seg = None if last else ("up", index, sub, data, pos + 7, toggle ^ 1)
            return self._send(bytes([sent_t << 4 | (7 - len(chunk)) << 1 | int(last)]) + chunk.ljust(7, b"\0"))
        if cs == 0 and self._seg and self._seg[0] == "down":
            _, index, sub, buf, toggle, size = self._seg
            t = (d[0] >> 4) & 1
            if t != toggle:
                return self._abort(index, sub, 0x05030000)
            buf += d[1:8 - ((d[0] >> 1) & 7)]
            if d[0] & 1:
                self._seg = None
                if len(buf) != size:
                    return self._abort(index, sub, 0x06070010)
                return self._complete(index, sub, bytes(buf), None, toggle)
            self._seg = ("down", index, sub, buf, toggle ^ 1, size)
            return self._send(bytes([0x20 | toggle << 4]))
        if self._seg:
            self._abort(self._seg[1], self._seg[2], 0x05040001)

    def _complete(self, index, sub, data, mux, toggle=None):
        o = self.eds.at(index, sub)
        n = size_of(o.data_type)
        if n is not None and len(data) != n:
            return self._abort(index, sub, 0x06070010)
        code = self.on_write(index, sub, data) if self.on_write else None
        if code:
            return self._abort(index, sub, code)
        self.values[(index, sub)] = bytes(data)
        self.writes.append((index, sub, bytes(data)))
        if mux is not None:
            self._send(bytes([0x60]) + mux)
        else:
            self._send(bytes([0x20 | toggle << 4]))
