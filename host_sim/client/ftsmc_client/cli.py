"""ftsmc-client: the command line of the library (docs/client.md).

Exit status: 0 done (move --wait: arrived by its deadline), 3 deadline
missed, 4 refused (the abort's sentence on stderr), 2 bad usage, 1 no
answer or bus error. Every result is one JSON line on stdout."""
import argparse
import csv
import json
import math
import sys

from . import motion
from .controller import DEFAULT_EDS, Controller, Refused
from .eds import REAL32, VISIBLE_STRING, EdsError
from .sdo import SdoAbort, SdoError

EXIT_OK, EXIT_NO_ANSWER, EXIT_USAGE, EXIT_MISSED, EXIT_REFUSED = 0, 1, 2, 3, 4


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise _Usage(message)


class _Usage(Exception):
    pass


def _parser():
    p = _Parser(prog="ftsmc-client", description="Commands the ftsmc controller over CANopen.")
    p.add_argument("--iface", default="vcan0", help="SocketCAN interface, or INTERFACE:CHANNEL (default vcan0)")
    p.add_argument("--node", type=int, default=127, help="the controller's node id (default 127)")
    p.add_argument("--eds", default=DEFAULT_EDS, help="the controller's EDS (default the committed one)")
    p.add_argument("--timeout", type=float, default=0.5, help="seconds to wait for each SDO answer")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("status")
    m = sub.add_parser("move")
    m.add_argument("q1", type=float)
    m.add_argument("q2", type=float)
    m.add_argument("--in", dest="duration", type=float, required=True, metavar="SECONDS")
    m.add_argument("--wait", action="store_true")
    w = sub.add_parser("waypoints")
    w.add_argument("file", metavar="FILE.csv")
    for c in ("hold", "stop", "reset", "params", "store", "restore"):
        sub.add_parser(c)
    g = sub.add_parser("get")
    g.add_argument("name")
    s = sub.add_parser("set")
    s.add_argument("name")
    s.add_argument("value")
    mo = sub.add_parser("monitor")
    mo.add_argument("--seconds", type=float, default=5.0)
    mo.add_argument("--plot", metavar="FILE.png")
    return p


def _finite(x, what):
    if not math.isfinite(x):
        raise _Usage("%s must be finite: %r" % (what, x))
    return x


def _read_waypoints(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise _Usage("cannot read %s: %s" % (path, e.strerror)) from None
    if not rows or set(rows[0]) != {"t", "q1", "q2"}:
        raise _Usage("%s: want columns t,q1,q2" % path)
    try:
        return [(_finite(float(r["t"]), "t"), _finite(float(r["q1"]), "q1"), _finite(float(r["q2"]), "q2"))
                for r in rows]
    except (TypeError, ValueError) as e:
        raise _Usage("%s: %s" % (path, e)) from None


def _parse_value(ctl, name, text):
    o = ctl.eds.find(name)
    try:
        if o.data_type == VISIBLE_STRING:
            return text
        if o.data_type == REAL32:
            return _finite(float(text), name)
        return int(text, 0)
    except ValueError:
        raise _Usage("%s: %r is not a value of its type" % (name, text)) from None


def _plot(samples, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise _Usage("--plot needs matplotlib (Debian python3-matplotlib), which is absent") from None
    fig, ax = plt.subplots(2, 1, sharex=True)
    t = [s["t_s"] for s in samples]
    ax[0].step(t, [motion.STATE[s["state"]] if s["state"] in motion.STATE else -1 for s in samples], where="post")
    ax[0].set_yticks(list(motion.STATE.values()), list(motion.STATE))
    ax[1].plot(t, [s["time_left_s"] for s in samples])
    ax[1].set_ylabel("time left to tf [s]")
    ax[1].set_xlabel("t [s]")
    fig.savefig(path)


def run(args, out):
    """Runs one command; returns the exit status."""
    if args.command == "waypoints":
        points = _read_waypoints(args.file)  # before the bus
    if args.command == "move":
        _finite(args.q1, "Q1"), _finite(args.q2, "Q2"), _finite(args.duration, "--in")
    if not 1 <= args.node <= 127:
        raise _Usage("--node must be in 1..127")
    with Controller(args.iface, node=args.node, eds=args.eds, timeout_s=args.timeout) as ctl:
        c = args.command
        code = EXIT_OK
        if c == "status":
            r = ctl.status()
        elif c == "move":
            r = ctl.move_to((args.q1, args.q2), args.duration, wait=args.wait)
            if args.wait and not r["arrived"]:
                code = EXIT_MISSED
        elif c == "waypoints":
            r = ctl.waypoints(points)
        elif c in ("hold", "stop", "reset", "store", "restore"):
            getattr(ctl, c)()
            r = {"done": c}
        elif c == "get":
            r = {"name": ctl.eds.find(args.name).name, "value": ctl.get(args.name)}
        elif c == "set":
            v = _parse_value(ctl, args.name, args.value)
            ctl.set(args.name, v)
            r = {"name": ctl.eds.find(args.name).name, "value": v}
        elif c == "params":
            r = ctl.params()
        elif c == "monitor":
            samples = ctl.monitor(args.seconds)
            if args.plot:
                _plot(samples, args.plot)
            r = {"samples": samples}
    out.write(json.dumps(r, sort_keys=True) + "\n")
    return code


def main(argv=None, out=None, err=None):
    out = out or sys.stdout
    err = err or sys.stderr
    try:
        args = _parser().parse_args(argv)
        return run(args, out)
    except _Usage as e:
        err.write("ftsmc-client: %s\n" % e)
        return EXIT_USAGE
    except SystemExit as e:  # --help
        return EXIT_OK if e.code in (0, None) else EXIT_USAGE
    except (EdsError, ValueError, OSError) as e:
        err.write("ftsmc-client: %s\n" % e)
        return EXIT_USAGE
    except SdoAbort as e:
        err.write("ftsmc-client: refused: 0x%08X %s (object 0x%04X:%d)\n" % (e.code, e.sentence, e.index, e.sub))
        return EXIT_REFUSED
    except Refused as e:
        err.write("ftsmc-client: refused: %s\n" % e.sentence)
        return EXIT_REFUSED
    except SdoError as e:
        err.write("ftsmc-client: %s\n" % e)
        return EXIT_NO_ANSWER
