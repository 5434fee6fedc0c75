"""Controller: the motion commands and the configuration of node 127 over SDO,
with every object taken from the controller's EDS by name (eds.py)."""
import os
import time

from . import motion
from . import bus as canbus
from .eds import Eds, EdsError, pack, unpack
from .sdo import SdoClient, SdoError

DEFAULT_EDS = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "controller",
                                            "ftsmc-controller.eds"))


# The answer to a fault reset, or to a hold from stopped, waits for the
# controller's CiA 402 walk of both drives, one after the other: each walk is
# bounded by the controller's enable timeout and one SDO timeout (3 s and
# 0.5 s by default, ControlConfig), so 8 s covers both with a margin; a
# healthy walk answers within a fraction of that.
WALK_ANSWER_TIMEOUT_S = 8.0


class Refused(Exception):
    """The controller refused a command after accepting its frame (a move
    refused by the admission check): code is the MoveRefusal, sentence says it."""

    def __init__(self, sentence, code=None, detail=None):
        self.sentence = sentence
        self.code = code
        self.detail = detail
        super().__init__(sentence)


def open_bus(iface):
    """"vcan0" (SocketCAN) or "INTERFACE:CHANNEL" ("virtual:test", "socketcan:can1")."""
    try:
        return canbus.open_bus(iface)
    except canbus.BusError as e:
        raise SdoError(str(e)) from None


class Controller:
    def __init__(self, iface, node=127, eds=DEFAULT_EDS, timeout_s=0.5, poll_s=0.02):
        self.eds = eds if isinstance(eds, Eds) else Eds.load(eds)
        # A name opens a bus of our own; a bus object (python-can's, or one
        # of bus.py) is the caller's to close.
        self._own_bus = isinstance(iface, str)
        self.bus = open_bus(iface) if self._own_bus else canbus.wrap(iface)
        self.sdo = SdoClient(self.bus, node, timeout_s)
        self.poll_s = poll_s

    def close(self):
        if self._own_bus:
            self.bus.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- objects --------------------------------------------------------------
    def get(self, name):
        o = self.eds.find(name)
        if not o.readable:
            raise EdsError("%s (0x%04X:%d) is %s: not readable" % (o.name, o.index, o.sub, o.access))
        return unpack(o.data_type, self.sdo.upload(o.index, o.sub))

    def set(self, name, value):
        """Writes value, packed by the object's DataType. A value outside the
        EDS's LowLimit..HighLimit, or an object not writable, is refused
        here (EdsError) before the bus is used."""
        o = self.eds.find(name)
        if not o.writable:
            raise EdsError("%s (0x%04X:%d) is %s: not writable" % (o.name, o.index, o.sub, o.access))
        data = pack(o.data_type, value)
        low, high = o.limits()
        if (low is not None and value < low) or (high is not None and value > high):
            raise EdsError("%s: %r is outside the EDS range [%s, %s]" % (o.name, value, o.low, o.high))
        self.sdo.download(o.index, o.sub, data)

    def _read_all(self, names):
        return {n: self.get(n) for n in names}

    def params(self):
        """Every readable object of the configuration records, by name."""
        objs = [o for r in motion.CONFIG_RECORDS for o in self.eds.record(r) if o.readable]
        if not objs:
            raise EdsError("%s has no configuration records %s" % (self.eds.source, motion.CONFIG_RECORDS))
        return self._read_all(o.name for o in objs)

    def status(self):
        s = self._read_all(o.name for r in ("motion-status", "waypoint-queue")
                           for o in self.eds.record(r) if o.readable)
        if motion.STATUSWORD not in s:
            raise EdsError("%s has no object %r" % (self.eds.source, motion.STATUSWORD))
        s["state"] = motion.STATE_NAME.get(s[motion.STATUSWORD], "unknown")
        return s

    def store(self):
        self.set(motion.STORE, motion.STORE_SIGNATURE)

    def restore(self):
        self.set(motion.RESTORE, motion.RESTORE_SIGNATURE)

    # -- commands -------------------------------------------------------------
    def _command(self, name, timeout_s=None):
        if timeout_s is None or timeout_s <= self.sdo.timeout_s:
            self.set(motion.CONTROLWORD, motion.COMMAND[name])
            return
        saved = self.sdo.timeout_s
        self.sdo.timeout_s = timeout_s
        try:
            self.set(motion.CONTROLWORD, motion.COMMAND[name])
        finally:
            self.sdo.timeout_s = saved

    def hold(self):
        """From stopped the controller walks both drives again before it
        answers (docs/motion.md): the answer may take WALK_ANSWER_TIMEOUT_S."""
        self._command("hold", WALK_ANSWER_TIMEOUT_S)

    def stop(self):
        """Quick stop; the controller stays up, stopped, until a hold."""
        self._command("stop")

    def reset(self):
        """Fault reset: answered once the controller walked both drives and
        holds the measured pose, or refused (the walk faulted: 0x08000000;
        not faulted: 0x08000022; not resettable: 0x06060000)."""
        self._command("fault_reset", WALK_ANSWER_TIMEOUT_S)

    def _state(self):
        return self.get(motion.STATUSWORD)

    def move_to(self, q_rad, duration_s, wait=False, check_timeout_s=2.0, grace_s=None):
        """Commands a move to q_rad in duration_s seconds.

        The frame's refusals come back as SdoAbort; a refusal of the
        admission check (which runs after the write is answered) as Refused.
        Returns {"accepted": True, "state": ...}; with wait=True also
        "arrived", "e_at_tf" ([rad, rad], the controller's error at tf) and
        "t_tf" (seconds from the accepted command to the end state seen by
        this client, to within one poll), polling until the move ends, or until
        duration_s + grace_s (default 1 s + 10 % of D) have passed and the
        controller's time left to tf has not decreased for grace_s."""
        for name, v in zip(motion.TARGET, q_rad):
            self.set(name, float(v))
        self.set(motion.DURATION, float(duration_s))
        t0 = time.monotonic()
        self._command("move")
        while self.get(motion.CHECK_PENDING):
            if time.monotonic() - t0 > check_timeout_s:
                raise SdoError("the admission check still pending after %.1f s" % check_timeout_s)
            time.sleep(self.poll_s)
        state = self._state()
        if state not in (motion.STATE["moving"], motion.STATE["arrived"], motion.STATE["deadline_missed"]) \
                and self.get(motion.LAST_COMMAND_REFUSAL) == 4:
            code, detail = self.get(motion.LAST_MOVE_REFUSAL), self.get(motion.LAST_MOVE_DETAIL)
            raise Refused("the move was refused by the admission check: %s (MoveRefusal %d, detail 0x%X)" % (
                motion.MOVE_REFUSAL.get(code, "unknown"), code, detail), code, detail)
        result = {"accepted": True, "state": motion.STATE_NAME.get(state, "unknown")}
        if not wait:
            return result
        t_accept = time.monotonic()
        grace = 1.0 + 0.1 * duration_s if grace_s is None else grace_s
        deadline = t_accept + duration_s + grace
        ends = (motion.STATE["arrived"], motion.STATE["deadline_missed"], motion.STATE["faulted"],
                motion.STATE["stopped"], motion.STATE["holding"])
        # The controller's clock says when tf comes, not the host's: in
        # lockstep (and under an emulator) its cycles run slower than real
        # time (the HIL rig under TCG: about 350 cycles/s at 1 kHz). So the
        # deadline moves on while the controller's time left to tf keeps
        # decreasing; a controller whose time left stands still for grace
        # seconds (or one that is not moving) is given up on.
        left = None
        while state not in ends and time.monotonic() < deadline:
            time.sleep(self.poll_s)
            state = self._state()
            if state != motion.STATE["moving"]:
                continue
            now_left = self.get(motion.TIME_LEFT)
            if left is None or now_left < left:
                left = now_left
                deadline = max(deadline, time.monotonic() + grace)
        t_end = time.monotonic() - t_accept
        result.update(state=motion.STATE_NAME.get(state, "unknown"),
                      arrived=state == motion.STATE["arrived"],
                      e_at_tf=[self.get(n) for n in motion.ERROR_AT_TF] if state in ends[:2] else None,
                      t_tf=round(t_end, 4))
        return result

    def waypoints(self, points, stall_s=None):
        """Streams the (t_s, q1_rad, q2_rad) points (t since the start) by the
        controller's waypoint RPDO: as many as the queue (0x2003:1) has room
        for, the controlword "waypoints start", then the rest whenever the
        queue has room, until the controller has taken every point into its
        reference (queued 0). A PDO gets no answer: the refused count
        (0x2003:6) says whether the controller refused a point, and then
        Refused names the last refusal (0x2003:5). SdoError if the queue
        stops draining for stall_s seconds (default 2 s + 10 times the
        largest gap between points: the controller's clock, not the host's,
        drains it). Returns the queue's counters and "sent"."""
        frames = [motion.pack_waypoint(t, (q1, q2)) for t, q1, q2 in points]
        if not frames:
            raise ValueError("no waypoints")
        if any(b[0] <= a[0] for a, b in zip(points, points[1:])):
            raise ValueError("waypoint times must increase")
        times = [0.0] + [p[0] for p in points]
        stall = 2.0 + 10.0 * max(b - a for a, b in zip(times, times[1:])) if stall_s is None else stall_s
        cob = self.eds.find(motion.WAYPOINT_RPDO).default_value(self.sdo.node)
        refused_before = self.get(motion.QUEUE[5])
        cap = motion.WAYPOINT_CAPACITY
        sent = 0

        def send_room():
            nonlocal sent
            room = cap - self.get(motion.QUEUE[0])
            while room > 0 and sent < len(frames):
                try:
                    self.bus.send(canbus.Frame(cob, frames[sent]))
                except canbus.BusError as e:
                    raise SdoError("waypoint RPDO 0x%03X: %s" % (cob, e)) from None
                sent += 1
                room -= 1

        def check_refused():
            refused = self.get(motion.QUEUE[5]) - refused_before
            if refused > 0:
                code = self.get(motion.QUEUE[4])
                raise Refused("%d of the %d waypoints sent were refused, the last: %s (WaypointRefusal %d)" % (
                    refused, sent, motion.WAYPOINT_REFUSAL.get(code, "unknown"), code), code, refused)

        send_room()
        self._command("waypoints_start")
        last, last_change = None, time.monotonic()
        while True:
            check_refused()
            queued = self.get(motion.QUEUE[0])
            if sent == len(frames) and queued == 0:
                break
            if queued != last:
                last, last_change = queued, time.monotonic()
            elif time.monotonic() - last_change > stall:
                raise SdoError("the waypoint queue stayed at %d for %.1f s (%d of %d points sent)" % (
                    queued, stall, sent, len(frames)))
            if sent < len(frames) and queued < cap:
                send_room()
            else:
                time.sleep(self.poll_s)
        r = self._read_all(motion.QUEUE)
        r["sent"] = sent
        return r

    def monitor(self, seconds, period_s=0.05):
        """Samples (t_s, state, time left to tf) every period_s for seconds."""
        out = []
        t0 = time.monotonic()
        while True:
            t = time.monotonic() - t0
            if t > seconds:
                return out
            st = self._state()
            out.append({"t_s": round(t, 4), "state": motion.STATE_NAME.get(st, "unknown"),
                        "time_left_s": self.get(motion.TIME_LEFT)})
            time.sleep(max(0.0, period_s - (time.monotonic() - t0 - t)))
