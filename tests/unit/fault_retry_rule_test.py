#!/usr/bin/python3
"""The SJA1000 retry rule of tests/fault/hil_fault.py on hand-made captures:
locate_losses finds the drive frame that can1 sent and can0 never got, at
its time, and gives up (None) when can0 holds a frame can1 never sent;
note_located gives up when the controller counted a socket drop or more
overruns than frames located; losses_in_window allows a retry only for a
WindowFail with a located loss inside its window: not for a loss outside
it, not for a plain failure (a torque, a fault code, a bit-identity), not
for losses that could not be located.
usage: fault_retry_rule_test.py SOURCE_DIR"""
import os
import sys

sys.path.insert(0, os.path.join(sys.argv[1], "tests", "fault"))
sys.path.insert(0, os.path.join(sys.argv[1], "tests", "hil"))
import hil_common as h  # noqa: E402
import hil_fault as f  # noqa: E402

failures = []


def expect(what, got, want):
    ok = got == want
    print(f"{'ok  ' if ok else 'FAIL'} {what}: {got!r} (want {want!r})")
    if not ok:
        failures.append(what)


def frame(t, iface, cid, data):
    return (t, iface, cid, data)


# 10 cycles: the controller's SYNC, then each drive's TPDO1 (data = cycle).
SYNC = h.cob("sync")
TPDO1 = {n: h.cob("tpdo1", n) for n in h.DRIVE_NODES}
LOST = (1.0062, TPDO1[2])  # node 2's TPDO1 of cycle 6, as can1 sent it
can1, can0 = [], []
for k in range(10):
    t = 1.0 + k * 1e-3
    can1.append(frame(t, "can1", SYNC, ""))
    can0.append(frame(t, "can0", SYNC, ""))
    for node, cid in TPDO1.items():
        d = f"{k:02X}{node:02X}000000000000"
        can1.append(frame(t + 2e-4, "can1", cid, d))
        if not (k == 6 and node == 2):  # node 2's frame of cycle 6 overran can0's FIFO
            can0.append(frame(t + 3e-4, "can0", cid, d))
lost = f.locate_losses(can1, can0)
expect("the frame can0 never got is located at its can1 time, with its id", lost, [LOST])
expect("nothing lost: nothing located", f.locate_losses(can1, can1), [])
stray = sorted(can0 + [frame(1.0045, "can0", TPDO1[1], "FFFFFFFFFFFFFFFF")])
expect("a drive frame on can0 that can1 never sent: not locatable", f.locate_losses(can1, stray), None)

expect("a drive frame at can0's end without a can1 echo (its exit) is no loss",
       f.locate_losses(can1, can0 + [frame(1.0099, "can0", h.cob("heartbeat", 2), "05")]), [LOST])
f.LOST_AT[0] = []
f.note_located(can1, can0, [{"rx_controller_overflows": 1, "rx_socket_drops": 0}])
expect("one overrun, one frame located", f.LOST_AT[0], [LOST])
f.LOST_AT[0] = []
f.note_located(can1, can0, [{"rx_controller_overflows": 1, "rx_socket_drops": 1}])
expect("a socket drop (in no capture): losses not located", f.LOST_AT[0], None)
f.LOST_AT[0] = []
f.note_located(can1, can0, [{"rx_controller_overflows": 2, "rx_socket_drops": 0}])
expect("more overruns than frames located: not located", f.LOST_AT[0], None)

inside = f.WindowFail("count off", 1.005, 1.009)
outside = f.WindowFail("count off", 1.0, 1.005)
expect("a loss inside the judged window allows a retry", f.losses_in_window(inside, [LOST]), [1.0062])
expect("a loss outside the judged window does not", f.losses_in_window(outside, [LOST]), [])
expect("losses not located do not", f.losses_in_window(inside, None), [])
expect("a plain failure (torque, fault code, bit-identity) never does",
       f.losses_in_window(h.Fail("torque 82 N m above the limit"), [LOST]), None)


def window_of(fn):
    try:
        fn()
    except f.WindowFail as e:
        return (e.t0, e.t1)
    return None


expect("window_check raises a WindowFail with its window",
       window_of(lambda: f.window_check(False, "x", 1.0, 2.0)), (1.0, 2.0))
expect("window_check passes a true condition", window_of(lambda: f.window_check(True, "x", 1.0, 2.0)), None)

if failures:
    print(f"{len(failures)} case(s) failed: {failures}")
    sys.exit(1)
print("all cases passed")
