"""ftsmc-client's exit statuses and JSON lines (host_sim/client/ftsmc_client/cli.py),
run in-process against the in-test SDO responder on python-can's virtual
interface (which connects buses of one process only). The motion state
changes a command needs are written by each test's on_write hook: the
responder is a double of the SDO framing, not of the controller."""
import io
import json
import os
import subprocess
import threading
import time
import unittest

from client_common import CLIENT_DIR, FIXTURE_EDS, channel, virtual_bus

from ftsmc_client import Eds, cli, motion
from sdo_responder import Responder

EDS = Eds.load(FIXTURE_EDS)
ST = motion.STATE
CW = EDS.find(motion.CONTROLWORD)
WP_COB = EDS.find(motion.WAYPOINT_RPDO).default_value(127)


class Cli:
    def __init__(self):
        self.ch = channel()
        self.bus = virtual_bus(self.ch)
        self.resp = Responder(self.bus, EDS)
        self.resp.set(motion.STATUSWORD, ST["holding"])

    def __enter__(self):
        self.resp.__enter__()
        return self

    def __exit__(self, *exc):
        self.resp.__exit__()
        self.bus.shutdown()

    def run(self, *argv):
        out, err = io.StringIO(), io.StringIO()
        rc = cli.main(["--iface", "virtual:" + self.ch, "--eds", FIXTURE_EDS, "--timeout", "1.0"] + list(argv),
                      out=out, err=err)
        lines = out.getvalue().splitlines()
        return rc, lines, err.getvalue()


def controlword_hook(resp, on_command):
    def hook(index, sub, data):
        if (index, sub) == (CW.index, CW.sub):
            return on_command(int.from_bytes(data, "little"))
        return None
    return hook


class ExitStatus(unittest.TestCase):
    # Catches: a read printed as anything but one JSON line, a wrong exit.
    def test_get_prints_one_json_line_with_the_name_and_value_and_exits_0(self):
        with Cli() as c:
            c.resp.set("limits.torque-limit-nm", 55.5)
            rc, lines, err = c.run("get", "limits.torque-limit-nm")
            self.assertEqual((rc, err), (0, ""))
            self.assertEqual(len(lines), 1)
            self.assertEqual(json.loads(lines[0]), {"name": "limits.torque-limit-nm", "value": 55.5})

    # Catches: a timeout reported as a refusal or as success.
    def test_no_answer_exits_1(self):
        with Cli() as c:
            c.resp.silent = True
            rc, lines, err = c.run("status")
            self.assertEqual((rc, lines), (1, []))
            self.assertIn("no SDO answer from node 127", err)

    # Catches: a refusal not mapped to 4 or its abort not decoded to the sentence.
    def test_a_refused_write_exits_4_with_the_abort_sentence_on_stderr(self):
        with Cli() as c:
            c.resp.on_write = lambda i, s, d: 0x06090032
            rc, lines, err = c.run("set", "limits.torque-limit-nm", "-1")
            self.assertEqual((rc, lines), (4, []))
            self.assertIn("0x06090032 value of parameter written too low", err)

    # Catches: bad usage reaching the bus, or exiting other than 2.
    def test_bad_usage_exits_2_before_the_bus(self):
        with Cli() as c:
            for argv in (["bogus"], ["move", "1", "2"], ["move", "nan", "0", "--in", "2"],
                         ["set", "motion-status.statusword", "1"], ["get", "no-such-object"],
                         ["set", "command.controlword", "six"], ["waypoints", "/nonexistent.csv"]):
                rc, lines, err = c.run(*argv)
                self.assertEqual((rc, lines), (2, []), argv)
                self.assertTrue(err.startswith("ftsmc-client: "), argv)
            self.assertEqual(c.resp.received, [])

    # Catches: the command script not wired to main()'s exit status.
    def test_the_command_exits_2_for_bad_usage_and_0_for_help(self):
        exe = os.path.join(CLIENT_DIR, "ftsmc-client")
        p = subprocess.run([exe, "move", "1"], capture_output=True, text=True, timeout=30)
        self.assertEqual(p.returncode, 2, p.stderr)
        p = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=30)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("monitor", p.stdout)


class Move(unittest.TestCase):
    END_AFTER_S = 0.2

    def move(self, end_state, errors):
        """move --wait where the hook ends the move END_AFTER_S after the controlword.
        Returns the exit status, stdout lines, stderr, the writes, and the bounds
        of t_tf that the responder's receipt times imply (see t_tf_bounds)."""
        with Cli() as c:
            end_set = []

            def on_command(cw):
                if cw != motion.COMMAND["move"]:
                    return 0x06090030
                c.resp.set(motion.STATUSWORD, ST["moving"])

                def end():
                    for n, e in zip(motion.ERROR_AT_TF, errors):
                        c.resp.set(n, e)
                    c.resp.set(motion.STATUSWORD, end_state)
                    end_set.append(time.monotonic())
                threading.Timer(self.END_AFTER_S, end).start()
            c.resp.on_write = controlword_hook(c.resp, on_command)
            rc, lines, err = c.run("move", "0.5", "-0.25", "--in", "0.3", "--wait")
            writes = {(i, s): d for i, s, d in c.resp.writes}
            bounds = self.t_tf_bounds(c.resp.received_at, end_set[0])
        return rc, lines, err, writes, bounds

    @staticmethod
    def t_tf_bounds(received_at, t_end_set):
        """The client starts t_tf after the answer to its first statusword read
        after the controlword (request r_s) and before its next request; it
        stops after the answer to the first read made after the end state was
        set (r_e) and before its next request (r_e1). One clock (one process):
        r_e - r_next <= t_tf <= r_e1 - r_s, whatever the machine's load."""
        read = bytes([0x40, 0x01, 0x20, 0x01, 0, 0, 0, 0])
        cw_at = [t for t, f in received_at if f[:4] == bytes([0x2B, 0x00, 0x20, 0x01])][-1]
        after = [(t, f) for t, f in received_at if t > cw_at]
        reads = [t for t, f in after if f == read]
        r_s = reads[0]
        r_next = min(t for t, f in after if t > r_s)
        r_e = min(t for t in reads if t > t_end_set)
        r_e1 = min(t for t, f in after if t > r_e)
        return r_e - r_next, r_e1 - r_s

    # Catches: targets or D not written before the controlword, arrival not
    # waited for, e_at_tf not read, keys of the JSON line, t_tf measured from
    # elsewhere than the accepted command to the end state seen.
    def test_move_wait_writes_targets_then_the_controlword_and_reports_the_arrival(self):
        rc, lines, err, writes, (lo, hi) = self.move(ST["arrived"], (0.001, -0.002))
        self.assertEqual((rc, err), (0, ""))
        r = json.loads(lines[0])
        self.assertEqual(set(r), {"accepted", "arrived", "e_at_tf", "t_tf", "state"})
        self.assertEqual((r["accepted"], r["arrived"], r["state"]), (True, True, "arrived"))
        # REAL32 values come back as float32: within half an ulp of 1e-3 rad.
        for got, want in zip(r["e_at_tf"], (0.001, -0.002)):
            self.assertAlmostEqual(got, want, delta=abs(want) * 2 ** -24)
        # t_tf is printed rounded to 1e-4 s: half of that either side.
        self.assertGreaterEqual(r["t_tf"], lo - 5e-5)
        self.assertLessEqual(r["t_tf"], hi + 5e-5)
        self.assertEqual(len(lines), 1)
        self.assertEqual(writes[(0x2000, 2)], bytes.fromhex("0000003f"))  # 0.5
        self.assertEqual(writes[(0x2000, 4)], bytes.fromhex("9a99993e"))  # 0.3f

    # Catches: a deadline-missed move reported as done (exit 0).
    def test_a_missed_deadline_exits_3_with_the_error_at_tf(self):
        rc, lines, err, _, _ = self.move(ST["deadline_missed"], (0.25, -0.5))
        self.assertEqual(rc, 3)
        r = json.loads(lines[0])
        self.assertEqual((r["accepted"], r["arrived"], r["state"], r["e_at_tf"]),
                         (True, False, "deadline_missed", [0.25, -0.5]))

    def slow_move(self, steps, arrive):
        """move --wait of D = 0.3 s against a controller whose clock runs
        slower than the host's: its time left to tf goes down by 0.3 / steps
        every 0.25 s of host time, and after `steps` of them it reports
        arrived (arrive) or stays moving with the time left frozen at 0.1 s."""
        with Cli() as c:
            def on_command(cw):
                c.resp.set(motion.STATUSWORD, ST["moving"])
                c.resp.set(motion.TIME_LEFT, 0.3)

                def tick(i=1):
                    if i >= steps:
                        if arrive:
                            c.resp.set(motion.STATUSWORD, ST["arrived"])
                        return
                    c.resp.set(motion.TIME_LEFT, 0.3 - 0.3 * i / steps)
                    t = threading.Timer(0.25, tick, (i + 1,))
                    t.daemon = True
                    t.start()
                threading.Timer(0.25, tick).start()
                return 0
            c.resp.on_write = controlword_hook(c.resp, on_command)
            t0 = time.monotonic()
            rc, lines, err = c.run("move", "0.5", "-0.25", "--in", "0.3", "--wait")
            return rc, json.loads(lines[0]), time.monotonic() - t0

    # Catches: a host-clock deadline (D + 1 s + 0.1 D = 1.33 s here) giving
    # up on a lockstep controller that is still getting to tf (2.25 s).
    def test_move_wait_follows_the_controllers_time_left_past_the_host_deadline(self):
        rc, r, dt = self.slow_move(9, arrive=True)
        self.assertEqual((rc, r["arrived"], r["state"]), (0, True, "arrived"))
        self.assertGreater(dt, 2.0)

    # Catches: waiting forever on a controller whose time left stands still.
    def test_move_wait_gives_up_when_the_time_left_stands_still(self):
        rc, r, dt = self.slow_move(3, arrive=False)
        self.assertEqual((rc, r["arrived"], r["state"], r["e_at_tf"]), (3, False, "moving", None))
        # The last decrease at 0.5 s, then grace (1.03 s) without one.
        self.assertLess(dt, 3.0)

    # Catches: a refusal of the admission check (after the frame's answer) taken as accepted.
    def test_a_move_refused_by_the_admission_check_exits_4_with_the_refusal(self):
        with Cli() as c:
            def on_command(cw):
                c.resp.set(motion.LAST_COMMAND_REFUSAL, 4)
                c.resp.set(motion.LAST_MOVE_REFUSAL, 7)
                c.resp.set(motion.LAST_MOVE_DETAIL, 1)
            c.resp.on_write = controlword_hook(c.resp, on_command)
            rc, lines, err = c.run("move", "0.5", "0", "--in", "2")
        self.assertEqual((rc, lines), (4, []))
        self.assertIn("torque limit exceeded (MoveRefusal 7, detail 0x1)", err)

    # Catches: a refusal of the controlword frame itself not exiting 4.
    def test_a_move_refused_by_its_frame_exits_4_with_the_abort_sentence(self):
        with Cli() as c:
            c.resp.on_write = controlword_hook(c.resp, lambda cw: 0x08000022)
            rc, lines, err = c.run("move", "0.5", "0", "--in", "2")
        self.assertEqual((rc, lines), (4, []))
        self.assertIn("because of the present device state", err)


class Commands(unittest.TestCase):
    # Catches: a command written with another controlword than docs/motion.md's.
    def test_hold_stop_reset_store_restore_write_their_values(self):
        with Cli() as c:
            for cmd in ("hold", "stop", "reset", "store", "restore"):
                rc, lines, err = c.run(cmd)
                self.assertEqual((rc, json.loads(lines[0])), (0, {"done": cmd}), err)
            self.assertEqual(c.resp.writes, [
                (0x2000, 1, b"\x02\x00"), (0x2000, 1, b"\x03\x00"), (0x2000, 1, b"\x04\x00"),
                (0x1010, 1, b"save"), (0x1011, 1, b"load")])

    # Catches: status or params missing an object of their records, or named otherwise than the EDS.
    def test_status_and_params_print_every_object_of_their_records(self):
        with Cli() as c:
            c.resp.set(motion.STATUSWORD, ST["following"])
            c.resp.set("law-parameters.v", 0.75)
            rc, lines, err = c.run("status")
            s = json.loads(lines[0])
            self.assertEqual((rc, s["state"], s[motion.STATUSWORD]), (0, "following", 7))
            want = {o.name for r in ("motion-status", "waypoint-queue") for o in EDS.record(r)} | {"state"}
            self.assertEqual(set(s), want)
            rc, lines, err = c.run("params")
            p = json.loads(lines[0])
            self.assertEqual(len(p), 29)
            self.assertEqual(p["law-parameters.v"], 0.75)

    @staticmethod
    def csv(pts):
        import tempfile
        with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
            f.write("t,q1,q2\n" + "".join("%g,%g,%g\n" % p for p in pts))
        return f.name

    def stream(self, pts, refuse=None):
        """waypoints FILE against a responder whose queue takes the RPDOs
        (refusing the point `refuse` says, as the controller counts it) and
        drains one point per 10 ms after the start. Returns rc, lines, err
        and the order of RPDOs and controlword writes."""
        path = self.csv(pts)
        queued = [0]
        order = []
        refused = [0]
        with Cli() as c:
            lock = threading.Lock()

            def on_rpdo(data):
                with lock:
                    order.append(("point", data))
                    if refuse and refuse(len(order)):
                        refused[0] += 1
                        c.resp.set(motion.QUEUE[4], 2)  # queue full
                        c.resp.set(motion.QUEUE[5], refused[0])
                        return
                    if queued[0] >= motion.WAYPOINT_CAPACITY:  # the controller's queue: counted, never more
                        refused[0] += 1
                        c.resp.set(motion.QUEUE[1], refused[0])
                        c.resp.set(motion.QUEUE[4], 2)
                        c.resp.set(motion.QUEUE[5], refused[0])
                        return
                    queued[0] += 1
                    c.resp.set(motion.QUEUE[0], queued[0])

            def hook(index, sub, data):
                if (index, sub) == (CW.index, CW.sub):
                    order.append(("cw", int.from_bytes(data, "little")))
                    threading.Thread(target=drain, daemon=True).start()
                return None

            def drain():
                for _ in range(2000):
                    time.sleep(0.01)
                    with lock:
                        if queued[0]:
                            queued[0] -= 1
                            c.resp.set(motion.QUEUE[0], queued[0])
            c.resp.on_pdo[WP_COB] = on_rpdo
            c.resp.on_write = hook
            rc, lines, err = c.run("waypoints", path)
        os.unlink(path)
        return rc, lines, err, order

    # Catches: points sent into a full queue (the responder counts them as
    # the controller does), packed with another unit or byte order, sent to
    # another COB-ID than the EDS's RPDO5 (the responder would not see them),
    # out of order, or all at once; the start not commanded after the
    # first points; an exit before the controller took every point.
    def test_waypoints_from_a_csv_are_streamed_by_rpdo_as_the_queue_drains(self):
        pts = [(0.02 * (i + 1), 0.1 * i - 1.0, -0.05 * i) for i in range(40)]
        rc, lines, err, order = self.stream(pts)
        self.assertEqual(rc, 0, err)
        r = json.loads(lines[0])
        self.assertEqual(r["sent"], 40)
        self.assertEqual((r["waypoint-queue.queued"], r["waypoint-queue.overflow-count"],
                          r["waypoint-queue.refused-count"]), (0, 0, 0))
        self.assertEqual(WP_COB, 0x27F)
        cap = motion.WAYPOINT_CAPACITY
        self.assertEqual(order[cap], ("cw", motion.COMMAND["waypoints_start"]))
        got = [motion.unpack_waypoint(d) for k, d in order if k == "point"]
        self.assertEqual(len(got), 40)
        for (t, q), (pt, p1, p2) in zip(got, pts):
            # The encoding's resolution: 1 us and 2^-13 rad, rounded: half of each.
            self.assertAlmostEqual(t, pt, delta=0.5e-6 + 1e-12)
            self.assertAlmostEqual(q[0], p1, delta=2 ** -14)
            self.assertAlmostEqual(q[1], p2, delta=2 ** -14)
        # An independent decoding of the first point: t = 20000 us, q1 = -1 rad = -8192.
        self.assertEqual(order[0][1], bytes.fromhex("204e0000" "00e0" "0000"))

    # Catches: a refused point (no abort for a PDO) that the client does
    # not notice, a wrong exit status or sentence for it.
    def test_a_point_the_controller_refuses_exits_4_with_its_refusal(self):
        pts = [(0.02 * (i + 1), 0.0, 0.0) for i in range(20)]
        rc, lines, err, order = self.stream(pts, refuse=lambda n: n == 18)
        self.assertEqual((rc, lines), (4, []), err)
        self.assertIn("refused: 1 of the", err)
        self.assertIn("queue full (WaypointRefusal 2)", err)

    # Catches: a time the controller would refuse (above 1000 s) sent
    # instead of refused before the bus.
    def test_a_point_beyond_1000_s_is_bad_usage_and_nothing_is_sent(self):
        rc, lines, err, order = self.stream([(0.5, 0.0, 0.0), (1000.5, 0.0, 0.0)])
        self.assertEqual((rc, order), (2, []), err)


class Monitor(unittest.TestCase):
    # Catches: samples without the state or the time left, time not
    # increasing, --plot writing no PNG.
    def test_monitor_prints_its_samples_in_one_json_line_and_plots_them(self):
        import tempfile
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            self.skipTest("python3-matplotlib absent (install-deps plots)")
        with Cli() as c, tempfile.TemporaryDirectory() as d:
            c.resp.set(motion.STATUSWORD, ST["moving"])
            c.resp.set(motion.TIME_LEFT, 1.25)
            png = os.path.join(d, "m.png")
            rc, lines, err = c.run("monitor", "--seconds", "0.2", "--plot", png)
            self.assertEqual(rc, 0, err)
            samples = json.loads(lines[0])["samples"]
            self.assertGreaterEqual(len(samples), 1)
            self.assertEqual({(s["state"], s["time_left_s"]) for s in samples}, {("moving", 1.25)})
            ts = [s["t_s"] for s in samples]
            self.assertEqual(ts, sorted(ts))
            self.assertLessEqual(ts[-1], 0.2)
            with open(png, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")


if __name__ == "__main__":
    unittest.main()
