"""The client's CAN transport: classic frames over a plain SocketCAN raw
socket (the standard library's AF_CAN), or any python-can bus.

A SocketCAN interface name ("vcan0", "can1") opens a raw socket with the
standard library alone. python-can is imported only for "INTERFACE:CHANNEL"
("virtual:test", "socketcan:can1") or a python-can bus passed in: importing
it reads some 300 modules, which costs seconds per command on a slow or
emulated host, where the SDO transfer itself takes milliseconds.
"""
import errno
import select
import socket
import struct
import time


class BusError(Exception):
    """The interface cannot be opened, or refused a frame or a read."""


class Frame:
    """One classic CAN frame: the fields the client reads and writes."""

    __slots__ = ("arbitration_id", "data", "is_extended_id", "is_remote_frame")

    def __init__(self, arbitration_id, data=b"", is_extended_id=False, is_remote_frame=False):
        self.arbitration_id = arbitration_id
        self.data = bytes(data)
        self.is_extended_id = is_extended_id
        self.is_remote_frame = is_remote_frame

    def __repr__(self):
        return "Frame(0x%X, %s)" % (self.arbitration_id, self.data.hex())


# struct can_frame (linux/can.h): 32-bit can_id with its flag bits, the
# length, three bytes of padding and reserved fields, eight data bytes.
CAN_FRAME = struct.Struct("=IB3x8s")
CAN_EFF_FLAG = 0x80000000
CAN_RTR_FLAG = 0x40000000
CAN_ERR_FLAG = 0x20000000
CAN_EFF_MASK = 0x1FFFFFFF
CAN_SFF_MASK = 0x000007FF


def encode_frame(frame):
    """struct can_frame bytes of a Frame (ValueError: id or length out of range)."""
    data = bytes(frame.data)
    if len(data) > 8:
        raise ValueError("a classic CAN frame carries at most 8 bytes, not %d" % len(data))
    mask = CAN_EFF_MASK if frame.is_extended_id else CAN_SFF_MASK
    if not 0 <= frame.arbitration_id <= mask:
        raise ValueError("CAN id 0x%X does not fit a %s frame" % (
            frame.arbitration_id, "29-bit" if frame.is_extended_id else "11-bit"))
    can_id = frame.arbitration_id
    if frame.is_extended_id:
        can_id |= CAN_EFF_FLAG
    if frame.is_remote_frame:
        can_id |= CAN_RTR_FLAG
    return CAN_FRAME.pack(can_id, len(data), data.ljust(8, b"\0"))


def decode_frame(raw):
    """The Frame of struct can_frame bytes, or None for an error frame or a
    record of another size (a CAN FD frame)."""
    if len(raw) != CAN_FRAME.size:
        return None
    can_id, dlc, data = CAN_FRAME.unpack(raw)
    if can_id & CAN_ERR_FLAG:
        return None
    ext = bool(can_id & CAN_EFF_FLAG)
    return Frame(can_id & (CAN_EFF_MASK if ext else CAN_SFF_MASK), data[:min(dlc, 8)], ext,
                 bool(can_id & CAN_RTR_FLAG))


class SocketCanBus:
    """A CAN_RAW socket on one interface. Own frames are not received (the
    socket option's default); other sockets on the host see them."""

    # How long send() retries a frame the kernel pushes back (ENOBUFS: the
    # interface's queue is full; EAGAIN): a burst leaves the queue within
    # a few frame times, so 100 ms means the bus is not draining.
    kSendRetryS = 0.1

    def __init__(self, channel):
        try:
            self._s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
        except (OSError, AttributeError) as e:
            raise BusError("no SocketCAN on this host: %s" % e) from None
        try:
            self._s.bind((channel,))
        except OSError as e:
            self._s.close()
            raise BusError("cannot open %s: %s" % (channel, e.strerror or e)) from None
        self._s.setblocking(False)
        self.channel = channel

    def send(self, frame):
        raw = encode_frame(frame)
        deadline = time.monotonic() + self.kSendRetryS
        while True:
            try:
                self._s.send(raw)
                return
            except OSError as e:
                if e.errno not in (errno.ENOBUFS, errno.EAGAIN) or time.monotonic() >= deadline:
                    raise BusError("send on %s: %s" % (self.channel, e.strerror or e)) from None
            time.sleep(0.001)

    def recv(self, timeout=None):
        """The next frame, or None when none came within timeout seconds
        (0: only one already queued; None: wait for ever)."""
        deadline = None if timeout is None else time.monotonic() + max(0.0, timeout)
        while True:
            try:
                f = decode_frame(self._s.recv(64))
            except (BlockingIOError, InterruptedError):
                left = None if deadline is None else deadline - time.monotonic()
                if left is not None and left <= 0:
                    return None
                select.select([self._s], [], [], left)
                continue
            except OSError as e:
                raise BusError("receive on %s: %s" % (self.channel, e.strerror or e)) from None
            if f is not None:
                return f

    def shutdown(self):
        self._s.close()


class PythonCanBus:
    """A python-can bus behind the same send/recv of Frames."""

    def __init__(self, bus, own=False):
        import can  # only here: see the module's docstring
        self._can = can
        self.bus = bus
        self._own = own

    @classmethod
    def open(cls, interface, channel):
        try:
            import can
        except ImportError as e:
            raise BusError("%s:%s needs python-can: %s" % (interface, channel, e)) from None
        try:
            return cls(can.Bus(interface=interface, channel=channel, receive_own_messages=False), own=True)
        except (can.CanError, OSError, ValueError, ImportError) as e:
            raise BusError("cannot open %s:%s: %s" % (interface, channel, e)) from None

    def send(self, frame):
        msg = self._can.Message(arbitration_id=frame.arbitration_id, data=frame.data,
                                is_extended_id=frame.is_extended_id, is_remote_frame=frame.is_remote_frame)
        try:
            self.bus.send(msg)
        except self._can.CanError as e:
            raise BusError("send: %s" % e) from None

    def recv(self, timeout=None):
        try:
            m = self.bus.recv(timeout)
        except self._can.CanError as e:
            raise BusError("receive: %s" % e) from None
        if m is None or m.is_error_frame:
            return None
        return Frame(m.arbitration_id, bytes(m.data), m.is_extended_id, m.is_remote_frame)

    def shutdown(self):
        if self._own:
            self.bus.shutdown()


def open_bus(iface):
    """"vcan0" (SocketCAN, standard library) or "INTERFACE:CHANNEL"
    (python-can: "virtual:test", "socketcan:can1")."""
    if ":" in iface:
        interface, _, channel = iface.partition(":")
        return PythonCanBus.open(interface, channel)
    return SocketCanBus(iface)


def wrap(bus):
    """A bus of this module as it is; a python-can bus behind PythonCanBus."""
    if isinstance(bus, (SocketCanBus, PythonCanBus)):
        return bus
    return PythonCanBus(bus)
