#!/usr/bin/python3
"""MCU checks for ctest -L mcu (and the benchmark script).

Subcommands (each exits 0 = pass, 1 = fail, 77 = skipped with a message):
  scenario   run the scenario image under QEMU and the host build of the same
             code, compare the summaries within tolerance
  exitcode   QEMU's exit status is the image's (semihosting SYS_EXIT_EXTENDED)
  symbols    forbidden symbols in the image and the libraries (nm)
  budgets    flash / RAM / worst-case step stack against toolchain/budgets.txt
  trace      one step per phase under `-d exec,nochain -singlestep`:
             instruction counts, and no __errno / malloc executed
Standard library only (Debian's /usr/bin/python3).
"""
import argparse
import collections
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile

SKIP = 77
QEMU_ARGS = ["-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "none",
             "-semihosting-config", "enable=on,target=native"]


def skip(msg):
    print("SKIP: " + msg)
    sys.exit(SKIP)


def need_cross(args, *paths):
    if not os.path.isdir(args.mcu_build):
        skip("no cross build at %s (run: cmake --workflow --preset cortex-m4f)" % args.mcu_build)
    for p in paths:
        if not os.path.exists(p):
            skip("%s missing in the cross build (rebuild: cmake --build %s)" % (p, args.mcu_build))


def need_qemu(args):
    if shutil.which(args.qemu) is None:
        skip("%s not found (toolchain/install-deps.sh installs it)" % args.qemu)


def run_qemu(args, image, extra=(), timeout=600):
    cmd = [args.qemu] + QEMU_ARGS + list(extra) + ["-kernel", image]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=timeout)
    # QEMU writes semihosting output to stderr.
    return p.returncode, p.stdout.decode(errors="replace") + p.stderr.decode(errors="replace")


def parse_summary(text):
    """key=value lines -> dict; floats taken from the exact .hex lines."""
    raw = {}
    for line in text.splitlines():
        if "=" in line:
            k, v = line.strip().split("=", 1)
            raw[k] = v
    out = {}
    for k, v in raw.items():
        if k.endswith(".hex"):
            out[k[:-4]] = struct.unpack("<f", struct.pack("<I", int(v, 16)))[0]
        elif k + ".hex" not in raw:
            out[k] = v
    return out


# Tolerances (docs/mcu.md, "Host vs target"). The same float code runs on
# both ISAs with -ffp-contract=off; what differs is libm (glibc against
# newlib's fdlibm ports, each within about one ulp): expf and powf in the law,
# sinf in the scenario's plant (trig in the law is ftsmc::sin_cos). The
# yardstick is the host run with every libm result moved by +-1 ulp
# (ftsmc-mcu-scenario-host-ulp). The tolerances below were set for an earlier
# chattering case (v = 20, paper layers) and are much wider than the spread
# of the current cases; measured figures in docs/mcu.md, "Host vs target".
EXACT = ("steps", "fault", "fault_name", "fault_step", "plant_ok", "exit_status",
         "t_final_s", "v", "ftsmc_mcu_summary")
# max |u| takes the libm-derived tolerance of the errors and states:
# max(5e-5, 1e-4 |host|), about 25x the 8-seed ulp spread (4.2e-6 rel.) and
# 60x the measured target difference (1.8e-6 rel.); the former 10 % would have
# passed a 2 N m error in a 22 N m peak.
TOL = [  # (key regex, absolute, relative)
    (r"(max_abs_u|e_tf|de_tf|e_final|q_final|dq_final|max_abs_e_after_tf|max_abs_de_after_tf)_\d",
     5e-5, 1e-4),
    (r"sum_sq_u_\d", 0.0, 0.06),
]


def compare(host, target):
    fails, rows, identical = [], [], 0
    keys = sorted(set(host) | set(target))
    for k in keys:
        if k not in host or k not in target:
            fails.append("%s: only in %s" % (k, "host" if k in host else "target"))
            continue
        h, t = host[k], target[k]
        base = k.split(".", 1)[1] if "." in k else k
        if base in EXACT or not isinstance(h, float):
            if h != t:
                fails.append("%s: host %r target %r (must be equal)" % (k, h, t))
            identical += 1 if h == t else 0
            continue
        identical += 1 if h == t else 0
        for rx, atol, rtol in TOL:
            if re.fullmatch(rx, base):
                tol = max(atol, rtol * abs(h))
                d = abs(t - h)
                rows.append((k, h, t, d, tol))
                if d > tol:
                    fails.append("%s: host %.9g target %.9g |diff| %.3g > tol %.3g" % (k, h, t, d, tol))
                break
        else:
            fails.append("%s: no tolerance rule" % k)
    return fails, rows, identical, len(keys)


def cmd_scenario(args):
    need_cross(args, args.image)
    need_qemu(args)
    rc_t, out_t = run_qemu(args, args.image)
    p = subprocess.run([args.host], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    rc_h, out_h = p.returncode, p.stdout.decode()
    target, host = parse_summary(out_t), parse_summary(out_h)
    print("target exit status %d, host exit status %d" % (rc_t, rc_h))
    fails, rows, ident, n = compare(host, target)
    print("%-32s %16s %16s %10s %10s" % ("key", "host", "target", "|diff|", "tol"))
    for k, h, t, d, tol in rows:
        print("%-32s %16.9g %16.9g %10.3g %10.3g" % (k, h, t, d, tol))
    print("bit-identical fields: %d of %d" % (ident, n))
    if rc_t != 0:
        fails.append("target exit status %d (expected 0: bounded-v case without fault)" % rc_t)
    if rc_h != 0:
        fails.append("host exit status %d" % rc_h)
    if target.get("paper.fault_name") != "error_out_of_range":
        fails.append("paper case: expected the documented error_out_of_range fault, got %r"
                     % target.get("paper.fault_name"))
    for f in fails:
        print("FAIL: " + f)
    return 1 if fails else 0


def cmd_exitcode(args):
    need_cross(args, args.image)
    need_qemu(args)
    rc, out = run_qemu(args, args.image, timeout=60)
    print(out.strip())
    print("qemu exit status %d, expected %d" % (rc, args.expect))
    return 0 if rc == args.expect else 1


FORBIDDEN = [
    (r"malloc|_malloc_r|free|_free_r|calloc|realloc|_sbrk|_sbrk_r|sbrk", "heap"),
    (r"_Znwj|_Znaj|_ZdlPv|_ZdaPv|_ZdlPvj|_ZdaPvj|_Znw.*|_Zna.*|_Zdl.*|_Zda.*", "operator new/delete"),
    (r"__cxa_allocate_exception|__cxa_throw|__cxa_begin_catch|__gxx_personality_v0|_Unwind_.*",
     "exceptions"),
    (r"__aeabi_d.*|__aeabi_[fil]2d|__aeabi_ui2d|__aeabi_ul2d|__extendsfdf2|__truncdfsf2|__.*df3",
     "software double precision"),
    (r"_ZTI.*|_ZTS.*|__dynamic_cast", "RTTI"),
    (r"printf|_printf_r|_vfprintf_r|puts|_write|_write_r", "stdio"),
]
# __errno: referenced only by newlib's libm wrappers on their error branches
# (expf: x > 88.72 or x < -103.97; powf: domain/overflow); the law keeps
# |q~| <= 10 so those branches are cold. Any other referrer fails.
ERRNO_ALLOWED_CALLERS = {"expf", "powf", "sinf", "cosf", "__math_err", "__math_oflowf",
                         "__math_uflowf", "__math_invalidf", "__math_divzerof"}


def nm_symbols(nm, path):
    p = subprocess.run([nm, path], stdout=subprocess.PIPE, stderr=subprocess.PIPE, check=True)
    syms = []
    for line in p.stdout.decode().splitlines():
        parts = line.split()
        if len(parts) >= 2 and len(parts[-2]) == 1:
            syms.append((parts[-2], parts[-1]))
    return syms


def errno_callers(objdump, image):
    callers = set()
    cur = None
    p = subprocess.run([objdump, "-d", "--no-show-raw-insn", image], stdout=subprocess.PIPE, check=True)
    for line in p.stdout.decode().splitlines():
        m = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if m:
            cur = m.group(1)
        elif re.search(r"\sb(l|\.w|)\s+[0-9a-f]+ <__errno>", line):
            callers.add(cur)
    return callers


def cmd_symbols(args):
    need_cross(args, *(args.image + args.lib))
    args.lib += [l for l in args.optional_lib if os.path.exists(l)]
    fails = []
    for path in args.image + args.lib:
        syms = nm_symbols(args.nm, path)
        kind = "image" if path in args.image else "library"
        names = {n for _, n in syms}
        for rx, what in FORBIDDEN:
            hit = sorted(n for n in names if re.fullmatch(rx, n))
            for n in hit:
                fails.append("%s (%s): %s [%s]" % (os.path.basename(path), kind, n, what))
        if kind == "library":
            und = sorted(n for t, n in syms if t == "U")
            print("%s: undefined references: %s" % (os.path.basename(path), " ".join(und)))
            if "__errno" in names:
                fails.append("%s references __errno directly" % os.path.basename(path))
        else:
            callers = errno_callers(args.objdump, path) if "__errno" in names else set()
            bad = callers - ERRNO_ALLOWED_CALLERS
            print("%s: %d symbols; __errno callers: %s" %
                  (os.path.basename(path), len(names), ", ".join(sorted(callers)) or "none"))
            if bad:
                fails.append("%s: __errno called from %s" % (os.path.basename(path), ", ".join(sorted(bad))))
    for f in fails:
        print("FAIL: " + f)
    if not fails:
        print("no heap, exception, RTTI, stdio or double-precision helper symbols")
    return 1 if fails else 0


# ---------- sizes and stack ----------

def read_budgets(path):
    b = {}
    for line in open(path):
        line = line.split("#", 1)[0].split()
        if len(line) == 2:
            b[line[0]] = int(line[1], 0)
    return b


def size_of(size_tool, path):
    p = subprocess.run([size_tool, "-t", path], stdout=subprocess.PIPE, check=True)
    lines = p.stdout.decode().splitlines()
    tot = lines[-1].split() if "-t" else None
    text, data, bss = int(tot[0]), int(tot[1]), int(tot[2])
    return text, data, bss


def parse_ci(dirs):
    """-fcallgraph-info=su: {symbol: (static bytes, dynamic?)} and edges."""
    frames, edges = {}, collections.defaultdict(set)
    for d in dirs:
        for root, _, files in os.walk(d):
            for f in files:
                if not f.endswith(".ci"):
                    continue
                txt = open(os.path.join(root, f)).read()
                for m in re.finditer(r'node: \{ title: "([^"]+)" label: "([^"]*)"', txt):
                    title = m.group(1).rsplit(":", 1)[-1]
                    sm = re.search(r"\\n(\d+) bytes \((static|dynamic[^)]*)\)", m.group(2))
                    if sm:
                        frames[title] = (int(sm.group(1)), sm.group(2))
                for m in re.finditer(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', txt):
                    edges[m.group(1).rsplit(":", 1)[-1]].add(m.group(2).rsplit(":", 1)[-1])
    return frames, edges


def reglist_bytes(s):
    n = 0
    for part in s.strip("{} ").split(","):
        part = part.strip()
        m = re.fullmatch(r"([rsd])(\d+)-[rsd](\d+)", part)
        if m:
            cnt = int(m.group(3)) - int(m.group(2)) + 1
            n += cnt * (8 if m.group(1) == "d" else 4)
        elif part:
            n += 8 if part.startswith("d") else 4
    return n


def objdump_graph(objdump, image):
    """Per function: stack bytes from its sp-decrementing instructions (summed:
    conservative) and direct callees (bl, b.w/b tail calls); blx = unknown."""
    p = subprocess.run([objdump, "-d", "--no-show-raw-insn", image], stdout=subprocess.PIPE, check=True)
    frames, calls, indirect = {}, collections.defaultdict(set), set()
    cur = None
    for line in p.stdout.decode().splitlines():
        m = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if m:
            cur = m.group(1)
            frames[cur] = 0
            continue
        if cur is None or "\t" not in line:
            continue
        ins = line.split("\t", 1)[1].strip()
        op = ins.split(None, 1)
        if not op:
            continue
        mn, rest = op[0], (op[1] if len(op) > 1 else "")
        if mn in ("push", "push.w", "vpush", "vpush.32", "vpush.64") or (
                mn.startswith("stmdb") and rest.startswith("sp!")):
            frames[cur] += reglist_bytes(rest[rest.index("{"):rest.index("}") + 1])
        elif mn in ("sub", "sub.w", "subw", "sub.n") and re.match(r"sp,\s*(sp,\s*)?#", rest):
            frames[cur] += int(re.search(r"#(\d+)", rest).group(1))
        elif re.match(r"(str|str\.w|strd)$", mn) and re.search(r"\[sp, #-(\d+)\]!", rest):
            frames[cur] += int(re.search(r"\[sp, #-(\d+)\]!", rest).group(1))
        mm = re.match(r"(bl|b|b\.w|b\.n)\s+[0-9a-f]+ <([^>+]+)>$", mn + " " + rest)
        if mm and (mm.group(1) == "bl" or mm.group(2) != cur):
            calls[cur].add(mm.group(2))
        if mn.startswith("blx"):
            indirect.add(cur)
    return frames, calls, indirect


def deepest(root, frame, callees, stack=()):
    if root in stack:
        raise RuntimeError("recursion: " + " -> ".join(stack + (root,)))
    best, path = 0, ()
    for c in sorted(callees(root)):
        d, p = deepest(c, frame, callees, stack + (root,))
        if d > best:
            best, path = d, p
    return frame(root) + best, (root,) + path


STEP = "_ZN5ftsmc3law4stepERKNS0_6ParamsERKNS0_5StateEfRKNS0_11MeasurementERKNS_9RefSampleE"


def step_stack(args, exclude=()):
    ci_frames, ci_edges = parse_ci([args.ci_dir])
    od_frames, od_calls, indirect = objdump_graph(args.objdump, args.image)

    def frame(f):
        return ci_frames[f][0] if f in ci_frames else od_frames.get(f, 0)

    def callees(f):
        # The linked image is the truth for what is called (inlining, tail
        # calls, library internals); .ci edges are added for our code.
        return ((od_calls.get(f, set()) | ci_edges.get(f, set())) & (set(od_frames) | set(ci_frames))) - set(exclude)

    total, path = deepest(STEP, frame, callees)
    rows = []
    for f in path:
        src = "su" if f in ci_frames else "objdump"
        rows.append((f, frame(f), src, od_frames.get(f)))
    reach, todo = set(), [STEP]
    while todo:
        f = todo.pop()
        if f not in reach:
            reach.add(f)
            todo.extend(callees(f))
    return total, rows, sorted(reach & indirect)


def cmd_budgets(args):
    need_cross(args, args.image, args.lib[0])
    budgets = read_budgets(args.budgets)
    fails = []
    libs = [l for l in args.lib if os.path.exists(l)]
    lt = ld = lb = 0
    for l in libs:
        t, d, b = size_of(args.size, l)
        print("%-24s text+rodata %6d  data %4d  bss %4d" % (os.path.basename(l), t, d, b))
        lt, ld, lb = lt + t, ld + d, lb + b
    it, idata, ibss = size_of(args.size, args.image)
    image_bss = ibss - 8192 if ibss >= 8192 else ibss  # .stack reservation is NOLOAD bss-like
    total, rows, indirect = step_stack(args)
    # Without fdlibm's Payne-Hanek reduction (__kernel_rem_pio2f, taken by
    # sinf/cosf only for |x| > 2^7 pi/2 = 201 rad; the paper's reference
    # keeps |q| below 14 rad): the stack of the path that actually runs.
    bounded, _, _ = step_stack(args, exclude=("__kernel_rem_pio2f",))
    demangle = {}
    try:
        p = subprocess.run(["arm-none-eabi-c++filt"], input="\n".join(r[0] for r in rows).encode(),
                           stdout=subprocess.PIPE, check=True)
        demangle = dict(zip([r[0] for r in rows], p.stdout.decode().splitlines()))
    except (OSError, subprocess.CalledProcessError):
        pass
    figures = [
        ("lib_flash", lt + ld, "text+rodata+data of %s" % " + ".join(map(os.path.basename, libs))),
        ("lib_ram", ld + lb, "data+bss of the same"),
        ("image_flash", it + idata, "text+rodata+data of %s" % os.path.basename(args.image)),
        ("image_ram", idata + image_bss, "data+bss of the image (8 KiB stack reservation excluded)"),
        ("step_stack", total, "deepest stack path from ftsmc::law::step"),
        ("step_stack_small_angle", bounded, "the same without __kernel_rem_pio2f (|q| < 201 rad)"),
    ]
    print("%-12s %8s %8s  %s" % ("figure", "bytes", "budget", "what"))
    for key, val, what in figures:
        bud = budgets.get(key + "_max")
        print("%-12s %8d %8s  %s" % (key, val, bud if bud is not None else "-", what))
        if bud is not None and val > bud:
            fails.append("%s = %d B exceeds the budget %d B (%s)" % (key, val, bud, args.budgets))
    print("\nstep stack, deepest path (frame bytes; source; objdump estimate):")
    for f, fr, src, od in rows:
        print("  %5d  %-7s %5s  %s" % (fr, src, "" if od is None else od, demangle.get(f, f)))
    if indirect:
        print("indirect calls reachable from step (not followed): " + ", ".join(indirect))
        fails.append("indirect calls on the step's call graph: stack bound incomplete")
    for f in fails:
        print("FAIL: " + f)
    return 1 if fails else 0


# ---------- instruction trace ----------

def cmd_trace(args):
    need_cross(args, args.image)
    need_qemu(args)
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "exec.log")
        rc, out = run_qemu(args, args.image, ["-singlestep", "-d", "exec,nochain", "-D", log])
        if rc != 0:
            print(out)
            print("FAIL: trace image exit status %d" % rc)
            return 1
        counts, funcs, cur, n = {}, {}, None, 0
        executed = collections.Counter()
        pat = re.compile(r"^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/[0-9a-f]+/[0-9a-f]+\] (\S*)")
        with open(log) as fh:
            for line in fh:
                m = pat.match(line)
                if not m:
                    continue
                sym = m.group(2)
                executed[sym] += 1
                if sym == "ftsmc_bench_begin":
                    cur, n = "pending", 0
                    continue
                if sym == "ftsmc_bench_end":
                    if cur not in (None, "pending"):
                        counts[cur] = n
                    cur = None
                    continue
                if cur == "pending":
                    cur = len(counts)
                    funcs[cur] = collections.Counter()
                if cur is not None:
                    n += 1
                    funcs[cur][sym] += 1
    names = ["empty_bracket", "tvsmc_reaching (t=0.5 s)", "tvsmc (t=3 s)", "ntsmc (t=7 s)",
             "PaperReference::sample"]
    print(out.strip())
    print("\ninstructions between the markers (QEMU -singlestep exec trace):")
    empty = counts.get(0, 0)
    for i in sorted(counts):
        top = ", ".join("%s %d" % (s, c) for s, c in funcs[i].most_common(6))
        print("  %-26s %6d  (net of bracket %d: %d)   %s" %
              (names[i] if i < len(names) else str(i), counts[i], empty, counts[i] - empty, top))
    bad = [s for s in ("__errno", "malloc", "_malloc_r", "_sbrk", "__cxa_pure_virtual") if executed[s]]
    if len(counts) < 5:
        print("FAIL: expected 5 marker brackets, found %d" % len(counts))
        return 1
    if bad:
        print("FAIL: executed " + ", ".join("%s x%d" % (s, executed[s]) for s in bad))
        return 1
    print("__errno executed: 0 times")
    return 0


def cmd_bench(args):
    """Instructions per step over the full closed-loop run: SysTick under
    -icount shift=S (2^S ns per instruction, SysTick = 25 MHz SYSCLK)."""
    need_cross(args, args.image)
    need_qemu(args)
    shift = args.shift
    ticks_per_insn = (1 << shift) / 40.0
    rc, out = run_qemu(args, args.image, ["-icount", "shift=%d" % shift])
    vals = {}
    for line in out.splitlines():
        if "=" in line:
            k, v = line.split("=", 1)
            if v.isdigit():
                vals[k] = int(v)
    if rc != 0 or "loop_empty_ticks" not in vals:
        print(out)
        print("FAIL: bench image exit status %d" % rc)
        return 1
    over = vals["loop_empty_ticks"] / ticks_per_insn
    print("Cortex-M4F (QEMU mps2-an386, -icount shift=%d: %.1f SysTick ticks per instruction)" %
          (shift, ticks_per_insn))
    print("instructions per call over the whole closed-loop run (bounded-v case, 10 s at 1 kHz)")
    print("%-28s %7s %9s %9s %9s" % ("phase", "steps", "min", "mean", "max"))
    for name, key in (("TVSMC, alpha active (t<=T)", "run_tvsmc_reaching"), ("TVSMC, T<t<=tf", "run_tvsmc"),
                      ("NTSMC, t>tf", "run_ntsmc"), ("PaperReference::sample", "run_reference")):
        n = vals[key + "_n"]
        if n == 0:
            print("%-28s %7d %9s %9s %9s" % (name, 0, "-", "-", "-"))
            continue
        tot = vals[key + "_sum_ticks_lo"] + (vals[key + "_sum_ticks_hi"] << 32)
        conv = lambda t: t / ticks_per_insn - over
        print("%-28s %7d %9.0f %9.0f %9.0f" % (name, n, conv(vals[key + "_min_ticks"]),
                                                conv(tot / n), conv(vals[key + "_max_ticks"])))
    print("(measurement overhead of %.0f instructions subtracted)" % over)
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mcu-build", required=True)
    ap.add_argument("--qemu", default="qemu-system-arm")
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("scenario")
    s.add_argument("--image", required=True)
    s.add_argument("--host", required=True)
    s = sub.add_parser("exitcode")
    s.add_argument("--image", required=True)
    s.add_argument("--expect", type=int, default=3)
    s = sub.add_parser("symbols")
    s.add_argument("--nm", default="arm-none-eabi-nm")
    s.add_argument("--objdump", default="arm-none-eabi-objdump")
    s.add_argument("--image", action="append", default=[])
    s.add_argument("--lib", action="append", default=[])
    s.add_argument("--optional-lib", action="append", default=[])
    s = sub.add_parser("budgets")
    s.add_argument("--budgets", required=True)
    s.add_argument("--size", default="arm-none-eabi-size")
    s.add_argument("--objdump", default="arm-none-eabi-objdump")
    s.add_argument("--image", required=True)
    s.add_argument("--lib", action="append", required=True,
                   help="first: required (libftsmc_law.a); further ones counted if present")
    s.add_argument("--ci-dir", required=True)
    s = sub.add_parser("trace")
    s.add_argument("--image", required=True)
    s = sub.add_parser("bench")
    s.add_argument("--image", required=True)
    s.add_argument("--shift", type=int, default=10)
    args = ap.parse_args()
    return {"scenario": cmd_scenario, "exitcode": cmd_exitcode, "symbols": cmd_symbols,
            "budgets": cmd_budgets, "trace": cmd_trace, "bench": cmd_bench}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
