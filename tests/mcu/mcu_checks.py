#!/usr/bin/python3
"""MCU checks for ctest -L mcu (and the benchmark script).

Subcommands (each exits 0 = pass, 1 = fail, 77 = skipped with a message):
  scenario   run the scenario image under QEMU and the host build of the same
             code, compare the summaries within tolerance
  exitcode   QEMU's exit status is the image's (semihosting SYS_EXIT_EXTENDED)
  symbols    forbidden symbols in the image and the libraries (nm)
  budgets    flash / RAM / worst-case step stack against toolchain/budgets.txt
  vectors    a board image's vector table (ELF) against a hand-transcribed
             list of IRQ numbers: size, initial SP, reset, each named slot,
             every other slot the default handler, reserved slots zero
  service    the service-mode image (scripted SDO commands) under QEMU against
             its host build: every line identical, the script's verdicts,
             the cycle's cost and stack against the service budgets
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
# both ISAs with -ffp-contract=off, and neither the law nor the scenario
# calls libm any more (trig, e^x and the NTSMC power are ftsmc::sin_cos,
# exp_f, pow_ratio), so the ctest entry also demands bit-identical fields
# (--require-bit-identical). The tolerances remain for builds that differ on
# purpose (FMA contraction). The yardstick is the host run with every result
# of those elementary functions moved by +-1 ulp (ftsmc-mcu-scenario-host-ulp).
# The tolerances below were set for an earlier chattering case (v = 20, paper
# layers) and are much wider than the spread of the current cases; measured
# figures in docs/mcu.md, "Host vs target".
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


def compare(host, target, quantum=lambda base: 0.0):
    """`quantum(base key)`: an absolute allowance added to the tolerance for
    fields that are measured through an integer wire unit."""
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
                tol = max(atol, rtol * abs(h)) + quantum(base)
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
    if args.require_bit_identical and ident != n:
        fails.append("%d of %d fields differ; with -ffp-contract=off on both sides and no libm in "
                     "the scenario, host and target must agree bit for bit (--require-bit-identical)"
                     % (n - ident, n))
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
# __errno: may be referenced only by newlib's libm wrappers on their error
# branches (expf: x > 88.72 or x < -103.97; powf: domain/overflow). The law
# no longer calls them (the images have no __errno at all); any other
# referrer fails.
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


def check_figures(figures, budgets, budgets_path, width):
    """Prints (key, bytes, what) rows against budgets.txt's <key>_max; returns the failures."""
    fails = []
    print("%-*s %8s %8s  %s" % (width, "figure", "bytes", "budget", "what"))
    for key, val, what in figures:
        bud = budgets.get(key + "_max")
        print("%-*s %8d %8s  %s" % (width, key, val, bud if bud is not None else "-", what))
        if bud is not None and val > bud:
            fails.append("%s = %d B exceeds the budget %d B (%s)" % (key, val, bud, budgets_path))
    return fails


def cmd_budgets(args):
    need_cross(args, args.image, args.lib[0])
    budgets = read_budgets(args.budgets)
    fails = []
    # Every library named must be there: one left out would shrink the
    # counted flash and RAM without a word.
    missing = [l for l in args.lib if not os.path.exists(l)]
    if missing:
        fails.append("library missing, its size would not be counted: %s (rebuild: cmake --build %s)"
                     % (", ".join(missing), args.mcu_build))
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
    fails += check_figures(figures, budgets, args.budgets, 12)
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
             "PaperReference::sample"] + [
                 "%s, delay comp %d" % (ph, d) for d in (1, 2) for ph in ("tvsmc_reaching", "tvsmc", "ntsmc")]
    print(out.strip())
    print("\ninstructions between the markers (QEMU -singlestep exec trace):")
    empty = counts.get(0, 0)
    for i in sorted(counts):
        top = ", ".join("%s %d" % (s, c) for s, c in funcs[i].most_common(8))
        print("  %-26s %6d  (net of bracket %d: %d)   %s" %
              (names[i] if i < len(names) else str(i), counts[i], empty, counts[i] - empty, top))
    bad = [s for s in ("__errno", "malloc", "_malloc_r", "_sbrk", "__cxa_pure_virtual") if executed[s]]
    if len(counts) < 11:
        print("FAIL: expected 11 marker brackets, found %d" % len(counts))
        return 1
    # One parseable line per phase: "step <phase> <instructions>", net of the bracket.
    print("\nnet instructions, one synthetic call (key phase instructions):")
    steps = {}
    for i, key in ((1, "tvsmc_alpha"), (2, "tvsmc"), (3, "ntsmc")):
        steps[key] = counts[i] - empty
        print("step %s %d" % (key, steps[key]))
    # With delay compensation for 1 and 2 periods, printed as
    # "step_dc <phase>_dc<periods> <instructions>", and the prediction's
    # cost (compensated minus uncompensated, the same call) as
    # "prediction_cost <phase>_dc<periods> <instructions>". The same
    # budget, every phase.
    steps_dc = {}
    for d in (1, 2):
        for j, key in enumerate(("tvsmc_alpha", "tvsmc", "ntsmc")):
            steps_dc["%s_dc%d" % (key, d)] = counts[5 + 3 * (d - 1) + j] - empty
            print("step_dc %s_dc%d %d" % (key, d, steps_dc["%s_dc%d" % (key, d)]))
    for k, v in steps_dc.items():
        print("prediction_cost %s %d" % (k, v - steps[k.rsplit("_dc", 1)[0]]))
    print("reference %d" % (counts[4] - empty))
    fails = ["executed " + ", ".join("%s x%d" % (s, executed[s]) for s in bad)] if bad else []
    if not bad:
        print("__errno executed: 0 times")
    fails += check_step_budget(args, steps, "synthetic call")
    fails += check_step_budget(args, steps_dc, "synthetic call, delay compensation")
    for f in fails:
        print("FAIL: " + f)
    return 1 if fails else 0


def check_step_budget(args, steps, what):
    """steps: phase -> instructions. Fails against step_insns_max of --budgets."""
    if not args.budgets:
        return []
    bud = read_budgets(args.budgets).get("step_insns_max")
    if bud is None:
        return ["%s has no step_insns_max" % args.budgets]
    fails = []
    for k, v in steps.items():
        if v > bud:
            fails.append("step %s: %d instructions (%s) exceed the budget %d (%s)" %
                         (k, v, what, bud, args.budgets))
    print("budget: step_insns_max %d per step, every phase (%s): %s" %
          (bud, what, "exceeded" if fails else "met"))
    return fails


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
    maxima, fails = {}, []
    for name, key, short in (("TVSMC, alpha active (t<=T)", "run_tvsmc_reaching", "tvsmc_alpha"),
                             ("TVSMC, T<t<=tf", "run_tvsmc", "tvsmc"),
                             ("NTSMC, t>tf", "run_ntsmc", "ntsmc"),
                             ("PaperReference::sample", "run_reference", None),
                             # One period of delay, compensated (bench.cpp).
                             ("TVSMC alpha, delay comp 1", "run_dc_tvsmc_reaching", "tvsmc_alpha_dc1"),
                             ("TVSMC, delay comp 1", "run_dc_tvsmc", "tvsmc_dc1"),
                             ("NTSMC, delay comp 1", "run_dc_ntsmc", "ntsmc_dc1")):
        n = vals[key + "_n"]
        if n == 0:
            print("%-28s %7d %9s %9s %9s" % (name, 0, "-", "-", "-"))
            if short:
                fails.append("no closed-loop step in phase %s" % short)
            continue
        tot = vals[key + "_sum_ticks_lo"] + (vals[key + "_sum_ticks_hi"] << 32)
        conv = lambda t: t / ticks_per_insn - over
        print("%-28s %7d %9.0f %9.0f %9.0f" % (name, n, conv(vals[key + "_min_ticks"]),
                                                conv(tot / n), conv(vals[key + "_max_ticks"])))
        if short:
            maxima[short] = (n, conv(vals[key + "_min_ticks"]), conv(tot / n),
                             conv(vals[key + "_max_ticks"]))
    print("(measurement overhead of %.0f instructions subtracted)" % over)
    # One parseable line per phase: "step_closed_loop <phase> <steps> <min> <mean> <max>".
    print("\nclosed loop, per phase (key phase steps min mean max):")
    for k, (n, lo, mean, hi) in maxima.items():
        print("step_closed_loop %s %d %.0f %.0f %.0f" % (k, n, lo, mean, hi))
    fails += check_step_budget(args, {k: round(v[3]) for k, v in maxima.items()},
                               "closed-loop maximum")
    for f in fails:
        print("FAIL: " + f)
    return 1 if fails else 0


# ---------- the control task on the target ----------

# The task's summaries are the controller's view: measured through the
# wire's integer units (ftsmc/wire_units.hpp). A libm difference of an ulp
# in the state can move a sample across a rounding boundary: one LSB, and
# never more, is added to the host-vs-target tolerance of those fields.
WIRE_POSITION_LSB_RAD = 2.0 * 3.14159265358979 / 65536  # 0x6064, 2^16 counts/rev
WIRE_VELOCITY_LSB_RADPS = 1e-4                           # 0x606C


def task_quantum(base):
    if re.fullmatch(r"de_tf_\d", base):
        return WIRE_VELOCITY_LSB_RADPS
    if re.fullmatch(r"(e_tf|e_final|q_final|max_abs_e_after_tf)_\d", base):
        return WIRE_POSITION_LSB_RAD
    return 0.0


TASK_SHIFT = 3  # -icount: 8 ns per instruction, 125 000 instructions per 1 ms period


def task_cycle_figures(target, shift):
    """Instructions per whole control cycle, per phase, from the image's
    SysTick readings under -icount (ticks * 40 ns / 2^shift ns)."""
    per_tick = 40.0 / (1 << shift)
    overhead = 2 * int(target.get("meter.empty_bracket_ticks", "0"))  # two working polls per cycle
    rows = {}
    for name in ("cycle_tvsmc_reaching", "cycle_tvsmc", "cycle_ntsmc"):
        n = int(target[name + ".n"])
        tot = int(target[name + ".sum_ticks_lo"]) + (int(target[name + ".sum_ticks_hi"]) << 32)
        conv = lambda t: max(0.0, (t - overhead) * per_tick)
        rows[name] = (n, conv(int(target[name + ".min_ticks"])), conv(tot / n) if n else 0.0,
                      conv(int(target[name + ".max_ticks"])))
    return rows


def cmd_cycles(args):
    """Instructions per whole control cycle per phase (the control-task image
    under -icount), for toolchain/bench-insns.sh: one `cycle <phase> <mean>`
    line per phase. A figure; the budget is enforced by the `task` check."""
    need_cross(args, args.image)
    need_qemu(args)
    rc, out = run_qemu(args, args.image, ["-icount", "shift=%d,sleep=off" % TASK_SHIFT])
    target = parse_summary(out)
    if rc != 0 or "cycle_tvsmc.n" not in target:
        print(out)
        print("FAIL: control-task image exit status %d" % rc)
        return 1
    names = {"cycle_tvsmc_reaching": "tvsmc_alpha", "cycle_tvsmc": "tvsmc", "cycle_ntsmc": "ntsmc"}
    print("%-12s %6s %8s %8s %8s" % ("phase", "cycles", "min", "mean", "max"))
    rows = task_cycle_figures(target, TASK_SHIFT)
    for name, (n, mn, mean, mx) in rows.items():
        print("%-12s %6d %8.0f %8.0f %8.0f" % (names[name], n, mn, mean, mx))
    for name, (n, mn, mean, mx) in rows.items():
        print("cycle %s %.0f" % (names[name], mean))
    return 0


# Indirect calls whose targets are known: (caller regex, target regex). The
# SDO server of service mode (Running::on_sdo_request, canopen::od's
# download/upload inlined into it) calls the accessors of the controller's
# table (task/controller_od.hpp: MotionObjects, Objects), and the
# store/restore accessors call ConfigStorage's function pointers
# (task/service.hpp: the lambdas of config_storage()). Every function of
# those families is taken as a callee of every indirect call site there:
# the bound is the deepest of them.
KNOWN_INDIRECT = [
    (r".*14on_sdo_request.*", r"_ZN5ftsmc4task2od(13MotionObjects|7Objects).*"),
    # write_store / write_restore: save and restore_defaults, the two
    # lambdas of (void*, const motion::Config&); load runs in start() only.
    (r"_ZN5ftsmc4task2od13MotionObjects.*", r"_ZZN5ftsmc4task14config_storage.*UlPvRKNS_6motion6ConfigEE.*"),
]


def deepest_from(args, image, ci_dirs, root_rx):
    """The deepest stack path from the function(s) matching root_rx (every
    instantiation of a template: the worst one), the indirect calls and the
    functions reachable from any of them. Indirect calls listed in
    KNOWN_INDIRECT are followed to every possible target; any other is
    returned as unresolved."""
    ci_frames, ci_edges = parse_ci(ci_dirs)
    od_frames, od_calls, indirect = objdump_graph(args.objdump, image)
    roots = sorted(f for f in od_frames if re.fullmatch(root_rx, f))
    if not roots:
        raise RuntimeError("no function matching %s in %s" % (root_rx, image))
    resolved = set()
    for f in sorted(indirect):
        for caller_rx, target_rx in KNOWN_INDIRECT:
            if re.fullmatch(caller_rx, f):
                # No target linked: no pointer of that family can exist
                # (config_storage() is the only maker of ConfigStorage), so
                # the call is never taken.
                targets = {g for g in od_frames if re.fullmatch(target_rx, g)}
                od_calls[f] = set(od_calls.get(f, set())) | targets
                resolved.add(f)
    indirect = set(indirect) - resolved

    def frame(f):
        return ci_frames[f][0] if f in ci_frames else od_frames.get(f, 0)

    def callees(f):
        return (od_calls.get(f, set()) | ci_edges.get(f, set())) & (set(od_frames) | set(ci_frames))

    best_total, best_path = -1, ()
    reach, todo = set(), list(roots)
    for r in roots:
        total, path = deepest(r, frame, callees)
        if total > best_total:
            best_total, best_path = total, path
    while todo:
        f = todo.pop()
        if f not in reach:
            reach.add(f)
            todo.extend(callees(f))
    return best_total, [(f, frame(f)) for f in best_path], sorted(reach & indirect), reach


# Software 64-bit division (libgcc): ~100+ cycles a call on Cortex-M; the
# cycle must not need it (hal::div_u64_by_small).
SOFT_DIV64 = ("__aeabi_uldivmod", "__aeabi_ldivmod", "__udivmoddi4", "__divmoddi4")


def cmd_task(args):
    """The control-task image under QEMU against its host build: summaries
    within the host-vs-target tolerance, the printed case's fault at the same
    cycle, and the whole firmware's cost per cycle against the budgets."""
    need_cross(args, args.image)
    need_qemu(args)
    extra = ["-icount", "shift=%d,sleep=off" % TASK_SHIFT]
    if args.machine:
        extra = ["-M", args.machine] + extra  # a later -M wins over QEMU_ARGS' mps2-an386
    rc_t, out_t = run_qemu(args, args.image, extra)
    print("machine: %s" % (args.machine or "mps2-an386"))
    p = subprocess.run([args.host], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    rc_h, out_h = p.returncode, p.stdout.decode()
    target_all, host = parse_summary(out_t), parse_summary(out_h)
    target = {k: v for k, v in target_all.items() if not k.startswith(("cycle_", "meter.", "sizeof."))}
    print("target exit status %d, host exit status %d" % (rc_t, rc_h))
    fails, rows, ident, n = compare(host, target, task_quantum)
    print("%-36s %16s %16s %10s %10s" % ("key", "host", "target", "|diff|", "tol"))
    for k, h, t, d, tol in rows:
        print("%-36s %16.9g %16.9g %10.3g %10.3g" % (k, h, t, d, tol))
    print("bit-identical fields: %d of %d" % (ident, n))
    if args.require_bit_identical and ident != n:
        differ = sorted(k for k in set(host) & set(target) if host[k] != target[k])
        fails.append("%d of %d fields differ (%s); the task's float code runs with -ffp-contract=off on "
                     "both sides and calls no libm, so host and target must agree bit for bit "
                     "(--require-bit-identical)" % (n - ident, n, ", ".join(differ)))
    if rc_t != 0 or rc_h != 0:
        fails.append("exit status target %d host %d (expected 0: the bus case runs all its cycles)" % (rc_t, rc_h))
    if target.get("task_paper.fault_name") != "law_fault" or target.get("task_paper.fault_detail") != "7":
        fails.append("paper case: expected law_fault / error_out_of_range (7), got %r / %r"
                     % (target.get("task_paper.fault_name"), target.get("task_paper.fault_detail")))
    for case in ("task_paper", "task_bus"):
        for k in ("tick_misses", "incomplete_cycles", "drive_send_failures"):
            if target.get(case + "." + k) != "0":
                fails.append("%s.%s = %r: the target did not keep the 1 kHz period" % (case, k, target.get(case + "." + k)))
    budgets = read_budgets(args.budgets)
    if "cycle_tvsmc.n" in target_all:
        cyc = task_cycle_figures(target_all, TASK_SHIFT)
        print("\ninstructions per whole control cycle (SYNC sent; both TPDO1 decoded and checked; law step;")
        print("both RPDO1 encoded; heartbeats when due), Cortex-M4F, QEMU -icount shift=%d:" % TASK_SHIFT)
        print("%-22s %6s %8s %8s %8s %8s" % ("phase", "cycles", "min", "mean", "max", "budget"))
        bud = budgets.get("cycle_insns_mean_max")
        for name, (cnt, mn, mean, mx) in cyc.items():
            print("%-22s %6d %8.0f %8.0f %8.0f %8s" % (name[6:], cnt, mn, mean, mx, bud))
            if bud is not None and mean > bud:
                fails.append("%s: mean %.0f instructions per cycle exceeds the budget %d" % (name, mean, bud))
    else:
        fails.append("the image printed no cycle figures")
    try:
        total, path, indirect, reach = deepest_from(args, args.image, args.ci_dir,
                                                    r"_ZN5ftsmc11ControlTask.*4pollEv")
        div64 = sorted(reach & set(SOFT_DIV64))
        print("software 64-bit division reachable from ControlTask::poll: %s" % (", ".join(div64) or "none"))
        if div64:
            fails.append("ControlTask::poll reaches %s" % ", ".join(div64))
        print("\nworst-case stack of one poll() (a whole cycle's work), deepest path: %d B" % total)
        for f, fr in path:
            print("  %5d  %s" % (fr, f))
        if indirect:
            fails.append("indirect calls below ControlTask::poll: stack bound incomplete (%s)" % ", ".join(indirect))
        b = budgets.get("cycle_stack_max")
        if b is not None and total > b:
            fails.append("cycle stack %d B exceeds the budget %d B" % (total, b))
    except RuntimeError as e:
        fails.append(str(e))
    for f in fails:
        print("FAIL: " + f)
    return 1 if fails else 0


# ---------- service mode on the target ----------

def parse_raw(text):
    """key=value lines -> dict of the exact strings (no float conversion)."""
    out = {}
    for line in text.splitlines():
        if "=" in line:
            k, v = line.strip().split("=", 1)
            out[k] = v
    return out


# The lines only the target prints: its own measurements.
SERVICE_TARGET_ONLY = ("cycle_", "idle_check.", "meter.")
# The cycle classes the budget applies to (service_main.cpp): the command
# path active (moving, following, a torque check pending) per law phase,
# the pose held per law phase, and per motion state. A class the script
# must reach is listed in SERVICE_REQUIRED.
SERVICE_CLASSES = ("cycle_cmd_tvsmc_alpha", "cycle_cmd_tvsmc", "cycle_cmd_ntsmc",
                   "cycle_hold_tvsmc_alpha", "cycle_hold_tvsmc", "cycle_hold_ntsmc",
                   "cycle_moving", "cycle_following")
SERVICE_REQUIRED = ("cycle_cmd_tvsmc_alpha", "cycle_cmd_tvsmc", "cycle_hold_tvsmc_alpha",
                    "cycle_hold_tvsmc", "cycle_hold_ntsmc", "cycle_moving", "cycle_following")
# What the script (service_scenario.cpp) must produce, in this order: the
# moves' verdicts as SDO answers of 0x2000:1, the motion states entered.
# 0x06040043: a move whose nominal torque exceeds the limit
# (task/motion_aborts.hpp, MoveRefusal 7 = kTorqueLimitExceeded, read back
# from 0x2001:3).
SERVICE_EXPECT = [
    ("state", "holding"), ("state", "moving"), ("sdo", "0x00002000:1 abort 0x00000000"),
    ("state", "arrived"), ("state", "following"), ("sdo", "0x00002000:1 abort 0x00000000"),
    ("state", "holding"), ("sdo", "0x00002000:1 abort 0x00000000"),
    ("sdo", "0x00002000:1 abort 0x06040043"), ("sdo", "0x00002001:3 abort 0x00000000 value 0x00000007"),
    ("state", "moving"), ("sdo", "0x00002000:1 abort 0x00000000"),
    ("sdo", "0x00002000:1 abort 0x00000000"), ("state", "arrived"),
    ("sdo", "0x00002000:1 abort 0x00000000"),
]


def stat_insns(target, name, shift, overhead):
    per_tick = 40.0 / (1 << shift)
    n = int(target[name + ".n"])
    tot = int(target[name + ".sum_ticks_lo"]) + (int(target[name + ".sum_ticks_hi"]) << 32)
    conv = lambda t: max(0.0, (t - overhead) * per_tick)
    return (n, conv(int(target[name + ".min_ticks"])) if n else 0.0, conv(tot / n) if n else 0.0,
            conv(int(target[name + ".max_ticks"])))


def cmd_service(args):
    """The service-mode image under QEMU against its host build: every line
    identical (the trace hash of every cycle among them), the script's
    verdicts and states, the cycle's cost per class against
    service_cycle_insns_mean_max / service_cycle_insns_peak_max, the idle
    loop's torque-check slice against service_idle_check_insns_max, the
    stack below poll() and below the slice."""
    need_cross(args, args.image)
    need_qemu(args)
    extra = ["-icount", "shift=%d,sleep=off" % TASK_SHIFT]
    rc_t, out_t = run_qemu(args, args.image, extra)
    p = subprocess.run([args.host], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    rc_h, out_h = p.returncode, p.stdout.decode()
    target_all, host = parse_raw(out_t), parse_raw(out_h)
    target = {k: v for k, v in target_all.items() if not k.startswith(SERVICE_TARGET_ONLY)}
    print("target exit status %d, host exit status %d" % (rc_t, rc_h))
    fails = []
    keys = sorted(set(host) | set(target))
    differ = [k for k in keys if host.get(k) != target.get(k)]
    print("lines: %d; identical on host and target: %d" % (len(keys), len(keys) - len(differ)))
    for k in differ:
        fails.append("%s: host %r target %r (host and target must agree bit for bit)" % (k, host.get(k), target.get(k)))
    if len(keys) < 40 or "service.trace_hash" not in target:
        fails.append("the image printed %d lines, no trace hash: the run did not complete" % len(keys))
    if rc_t != 0 or rc_h != 0:
        fails.append("exit status target %d host %d (expected 0: the script ran to its stop)" % (rc_t, rc_h))
    events = [target[k] for k in sorted(k for k in target if k.startswith("service.event_"))]
    got = []
    for e in events:
        f = e.split(" ", 2)
        if f[1] == "state":
            got.append(("state", f[2].split(" ")[0]))
        elif f[2].startswith(("0x00002000:1", "0x00002001:3")):
            got.append(("sdo", f[2] if f[2].startswith("0x00002001") else f[2].rsplit(" value", 1)[0]))
    print("script: " + "; ".join("%s %s" % g for g in got))
    if got != SERVICE_EXPECT:
        fails.append("the script's states and verdicts %r, expected %r" % (got, SERVICE_EXPECT))
    for k in ("service.cycles_following", "service.cycles_waypoint_underflow", "service.cycles_checking"):
        if int(target.get(k, "0")) == 0:
            fails.append("%s = 0: the script did not reach it" % k)
    budgets = read_budgets(args.budgets)
    overhead = 2 * int(target_all.get("meter.empty_bracket_ticks", "0"))
    mean_b = budgets.get("service_cycle_insns_mean_max")
    peak_b = budgets.get("service_cycle_insns_peak_max")
    if mean_b is None or peak_b is None:
        fails.append("no service_cycle_insns_mean_max / _peak_max in %s" % args.budgets)
    print("\ninstructions per whole control cycle in service mode (SYNC; both TPDO1/TPDO2 decoded and")
    print("checked; an SDO request when one came; the supervisor; law step; both RPDO1; telemetry and")
    print("heartbeats when due), Cortex-M4F, QEMU -icount shift=%d:" % TASK_SHIFT)
    print("%-28s %6s %8s %8s %8s %12s" % ("class", "cycles", "min", "mean", "max", "budget"))
    for name in SERVICE_CLASSES:
        if name + ".n" not in target_all:
            fails.append("the image printed no %s" % name)
            continue
        n, mn, mean, mx = stat_insns(target_all, name, TASK_SHIFT, overhead)
        print("%-28s %6d %8.0f %8.0f %8.0f %5s / %5s" % (name[6:], n, mn, mean, mx, mean_b, peak_b))
        if n == 0:
            if name in SERVICE_REQUIRED:
                fails.append("no cycle of class %s: the script must reach it" % name)
            continue
        if mean_b is not None and mean > mean_b:
            fails.append("%s: mean %.0f instructions per cycle exceeds the budget %d" % (name, mean, mean_b))
        if peak_b is not None and mx > peak_b:
            fails.append("%s: max %.0f instructions per cycle exceeds the budget %d" % (name, mx, peak_b))
    # The cycles that take an SDO request or re-arm the law (a command
    # applied, a move activated): their own ceiling.
    n, mn, mean, mx = stat_insns(target_all, "cycle_command", TASK_SHIFT, overhead)
    cb = budgets.get("service_command_cycle_insns_max")
    print("%-28s %6d %8.0f %8.0f %8.0f %12s" % ("command (SDO in, re-arm)", n, mn, mean, mx, cb))
    if n == 0:
        fails.append("no command cycle measured")
    if cb is None:
        fails.append("no service_command_cycle_insns_max in %s" % args.budgets)
    elif mx > cb:
        fails.append("command cycle: max %.0f instructions exceeds the budget %d" % (mx, cb))
    # The idle loop's slice: kIdleCheckSamples samples of a pending check per period.
    n, mn, mean, mx = stat_insns(target_all, "idle_check", TASK_SHIFT, int(target_all.get("meter.empty_bracket_ticks", "0")))
    ib = budgets.get("service_idle_check_insns_max")
    print("idle-loop torque check slice (per period with a check pending): %d calls, min %.0f mean %.0f max %.0f"
          " instructions (budget %s)" % (n, mn, mean, mx, ib))
    print("idle_check %d %.0f %.0f %.0f" % (n, mn, mean, mx))
    if n == 0:
        fails.append("no torque check ran in the idle loop")
    if ib is None:
        fails.append("no service_idle_check_insns_max in %s" % args.budgets)
    elif mx > ib:
        fails.append("idle-loop check slice: max %.0f instructions exceeds the budget %d" % (mx, ib))
    try:
        for rx, key in ((r"_ZN5ftsmc11ControlTask.*4pollEv", "service_cycle_stack_max"),
                        (r"_ZN5ftsmc6motion17advance_admission.*", "service_idle_check_stack_max")):
            total, path, indirect, reach = deepest_from(args, args.image, args.ci_dir, rx)
            div64 = sorted(reach & set(SOFT_DIV64))
            b = budgets.get(key)
            print("\nworst-case stack below %s: %d B (budget %s)" % (path[0][0], total, b))
            for f, fr in path:
                print("  %5d  %s" % (fr, f))
            if div64:
                fails.append("%s reaches %s" % (path[0][0], ", ".join(div64)))
            if indirect:
                fails.append("indirect calls below %s: stack bound incomplete (%s)" % (path[0][0], ", ".join(indirect)))
            if b is None:
                fails.append("no %s in %s" % (key, args.budgets))
            elif total > b:
                fails.append("stack below %s: %d B exceeds the budget %d B" % (path[0][0], total, b))
    except RuntimeError as e:
        fails.append(str(e))
    for f in fails:
        print("FAIL: " + f)
    return 1 if fails else 0


def section_sizes(size_tool, image):
    p = subprocess.run([size_tool, "-A", image], stdout=subprocess.PIPE, check=True)
    out = {}
    for line in p.stdout.decode().splitlines():
        f = line.split()
        if len(f) >= 2 and f[0].startswith(".") and f[1].isdigit():
            out[f[0]] = int(f[1])
    return out


# Cortex-M4F exception entry with the FP context (lazy stacking reserves it):
# 8 core + 18 FP words (ARMv7-M ARM B1.5.7).
EXCEPTION_FRAME_FP_BYTES = 104


def cmd_footprint(args):
    """The whole firmware as a board links it (footprint_main.cpp: ControlTask
    + FDCAN driver + SysTick clock): flash, RAM, stack of a cycle and of the
    interrupts on top, against toolchain/budgets.txt (keys <prefix><figure>_max).
    --idle-root: a function the main loop calls besides poll() (the service
    image's torque-check slice); the main context's stack is the deeper of
    the two."""
    need_cross(args, args.image)
    budgets = read_budgets(args.budgets)
    sec = section_sizes(args.size, args.image)
    flash = sec.get(".isr_vector", 0) + sec.get(".text", 0) + sec.get(".data", 0)
    ram = sec.get(".data", 0) + sec.get(".bss", 0)
    fails = []
    total, path, indirect, reach = deepest_from(args, args.image, args.ci_dir, r"_ZN5ftsmc11ControlTask.*4pollEv")
    root = "ControlTask::poll()"
    for rx in args.idle_root:
        t2, p2, ind2, reach2 = deepest_from(args, args.image, args.ci_dir, rx)
        print("deepest stack below %s: %d B (poll(): %d B)" % (p2[0][0], t2, total))
        indirect, reach = sorted(set(indirect) | set(ind2)), reach | reach2
        if t2 > total:
            total, path, root = t2, p2, p2[0][0]
    isr = {}
    for name in ("FDCAN1_IT0_IRQHandler", "SysTick_Handler"):
        isr[name] = deepest_from(args, args.image, args.ci_dir, re.escape(name))[0]
    worst_isr = max(isr.values())
    pre = args.prefix
    figures = [
        (pre + "firmware_flash", flash, "text+rodata+data of %s (vectors and startup included)" % os.path.basename(args.image)),
        (pre + "firmware_ram", ram, "data+bss: the static ControlTask, FdcanPort (32-frame RX ring), clock (stack excluded)"),
        (pre + "cycle_stack", total, "deepest stack of the main loop (below %s)" % root),
        (pre + "cycle_stack_with_isr", total + EXCEPTION_FRAME_FP_BYTES + worst_isr,
         "the same preempted by the deepest interrupt: + FP exception frame + that ISR's stack"),
    ]
    for key, _, _ in figures:
        if key + "_max" not in budgets:
            fails.append("no budget %s_max in %s" % (key, args.budgets))
    fails += check_figures(figures, budgets, args.budgets, 20 + len(pre))
    print("interrupts: " + ", ".join("%s %d B" % kv for kv in sorted(isr.items())) +
          "; a cycle preempted by the deepest: %d + %d (FP exception frame) + %d = %d B"
          % (total, EXCEPTION_FRAME_FP_BYTES, worst_isr, total + EXCEPTION_FRAME_FP_BYTES + worst_isr))
    print("deepest path (%s):" % root)
    for f, fr in path:
        print("  %5d  %s" % (fr, f))
    if indirect:
        fails.append("indirect calls below the main loop's roots: %s" % ", ".join(indirect))
    div64 = sorted(reach & set(SOFT_DIV64))
    if div64:
        fails.append("the main loop's roots reach %s" % ", ".join(div64))
    for f in fails:
        print("FAIL: " + f)
    return 1 if fails else 0


# ---------- a board image's vector table ----------

# ARMv7-M ARM B1.5.2: slots 7..10 and 13 of the core's 16 are reserved.
RESERVED_CORE_SLOTS = (7, 8, 9, 10, 13)


def cmd_vectors(args):
    """The .isr_vector words of a board ELF against --irqs (number of external
    lines) and --expect NAME=IRQn (IRQn -1 = SysTick, slot 15; n >= 0 = slot
    16 + n): each named handler's address with the Thumb bit in its slot,
    the default handler in every other used slot, zero in the reserved ones."""
    need_cross(args, args.image)
    syms = {}
    p = subprocess.run([args.nm, args.image], stdout=subprocess.PIPE, check=True)
    for line in p.stdout.decode().splitlines():
        f = line.split()
        if len(f) == 3:
            syms[f[2]] = int(f[0], 16)
    fails = []
    with tempfile.TemporaryDirectory() as tmp:
        raw = os.path.join(tmp, "vectors.bin")
        subprocess.run([args.objcopy, "-O", "binary", "--only-section=.isr_vector", args.image, raw], check=True)
        data = open(raw, "rb").read()
    words = list(struct.unpack("<%dI" % (len(data) // 4), data[:len(data) // 4 * 4]))
    want_len = 16 + args.irqs
    print("%s: .isr_vector %d words, expected 16 + %d = %d" % (os.path.basename(args.image), len(words),
                                                               args.irqs, want_len))
    if len(words) != want_len:
        fails.append("vector table has %d slots, expected %d" % (len(words), want_len))
    base = syms.get(args.table_symbol)
    if base != args.base:
        fails.append("%s at %s, expected 0x%08x (where the core fetches it after reset)"
                     % (args.table_symbol, "?" if base is None else "0x%08x" % base, args.base))

    def thumb(name):
        if name not in syms:
            fails.append("no symbol %s in the image" % name)
            return None
        return syms[name] | 1

    expected = {0: ("initial SP = __stack_top__", syms.get("__stack_top__")), 1: ("Reset_Handler", thumb("Reset_Handler"))}
    for slot in RESERVED_CORE_SLOTS:
        expected[slot] = ("reserved", 0)
    for spec in args.expect:
        name, irq = spec.split("=")
        slot = 16 + int(irq)  # CMSIS: SysTick_IRQn = -1 is slot 15, IRQ n is slot 16 + n
        expected[slot] = (name, thumb(name))
    default = thumb(args.default)
    for slot in range(want_len):
        what, val = expected.get(slot, (args.default, default))
        got = words[slot] if slot < len(words) else None
        if slot in expected and slot >= 2 and what != "reserved":
            print("  slot %3d (%s): 0x%08x, expected 0x%08x" % (slot, what, got or 0, val or 0))
        if got != val:
            fails.append("slot %d (%s%s): 0x%08x, expected %s" % (
                slot, what, "" if slot < 16 else ", IRQ %d" % (slot - 16), got or 0,
                "?" if val is None else "0x%08x" % val))
    print("other slots: %s (0x%08x)" % (args.default, default or 0))
    for f in fails:
        print("FAIL: " + f)
    return 1 if fails else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mcu-build", required=True)
    ap.add_argument("--qemu", default="qemu-system-arm")
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("scenario")
    s.add_argument("--image", required=True)
    s.add_argument("--host", required=True)
    s.add_argument("--require-bit-identical", action="store_true",
                   help="fail unless every field is bit-identical (the law and the scenario call no "
                        "libm; off for an FMA-contracted build, where the tolerances apply)")
    s = sub.add_parser("exitcode")
    s.add_argument("--image", required=True)
    s.add_argument("--expect", type=int, default=3)
    s = sub.add_parser("symbols")
    s.add_argument("--nm", default="arm-none-eabi-nm")
    s.add_argument("--objdump", default="arm-none-eabi-objdump")
    s.add_argument("--image", action="append", default=[])
    s.add_argument("--lib", action="append", default=[])
    s = sub.add_parser("budgets")
    s.add_argument("--budgets", required=True)
    s.add_argument("--size", default="arm-none-eabi-size")
    s.add_argument("--objdump", default="arm-none-eabi-objdump")
    s.add_argument("--image", required=True)
    s.add_argument("--lib", action="append", required=True,
                   help="every one required; the first (libftsmc_law.a) decides whether there is a cross build")
    s.add_argument("--ci-dir", required=True)
    s = sub.add_parser("trace")
    s.add_argument("--image", required=True)
    s.add_argument("--budgets", help="fail if a phase exceeds step_insns_max of this file")
    s = sub.add_parser("bench")
    s.add_argument("--image", required=True)
    s.add_argument("--budgets", help="fail if a phase's maximum exceeds step_insns_max")
    s.add_argument("--shift", type=int, default=10)
    s = sub.add_parser("task")
    s.add_argument("--image", required=True)
    s.add_argument("--host", required=True)
    s.add_argument("--budgets", required=True)
    s.add_argument("--objdump", default="arm-none-eabi-objdump")
    s.add_argument("--ci-dir", action="append", required=True)
    s.add_argument("--machine", default="", help="QEMU machine (default mps2-an386; mps2-an500 for Cortex-M7)")
    s.add_argument("--require-bit-identical", action="store_true",
                   help="fail unless every field is bit-identical (as for scenario)")
    s = sub.add_parser("service")
    s.add_argument("--image", required=True)
    s.add_argument("--host", required=True)
    s.add_argument("--budgets", required=True)
    s.add_argument("--objdump", default="arm-none-eabi-objdump")
    s.add_argument("--ci-dir", action="append", required=True)
    s = sub.add_parser("footprint")
    s.add_argument("--image", required=True)
    s.add_argument("--budgets", required=True)
    s.add_argument("--prefix", default="", help="budget keys <prefix><figure>_max (service_ for the service image)")
    s.add_argument("--idle-root", action="append", default=[],
                   help="regex of a function the main loop calls besides poll() (its stack counts too)")
    s.add_argument("--size", default="arm-none-eabi-size")
    s.add_argument("--objdump", default="arm-none-eabi-objdump")
    s.add_argument("--ci-dir", action="append", required=True)
    s = sub.add_parser("vectors")
    s.add_argument("--image", required=True)
    s.add_argument("--nm", default="arm-none-eabi-nm")
    s.add_argument("--objcopy", default="arm-none-eabi-objcopy")
    s.add_argument("--irqs", type=int, required=True, help="external interrupt lines (IRQn 0 .. irqs - 1)")
    s.add_argument("--expect", action="append", default=[], help="HANDLER=IRQn (-1 = SysTick)")
    s.add_argument("--default", default="Default_Handler")
    s.add_argument("--table-symbol", default="g_vector_table")
    s.add_argument("--base", type=lambda v: int(v, 0), default=0x08000000)
    s = sub.add_parser("cycles")
    s.add_argument("--image", required=True)
    args = ap.parse_args()
    return {"service": cmd_service, "cycles": cmd_cycles, "footprint": cmd_footprint, "task": cmd_task, "scenario": cmd_scenario, "exitcode": cmd_exitcode, "symbols": cmd_symbols,
            "budgets": cmd_budgets, "trace": cmd_trace, "bench": cmd_bench, "vectors": cmd_vectors}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
