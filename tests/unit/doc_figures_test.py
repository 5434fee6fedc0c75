#!/usr/bin/python3
"""README.md and the docs quote the figures of the committed full runs.

Paper: docs/paper/figures.json is what host_sim/scripts/run-paper wrote
(paper_figures.py). Each case's command is re-run here (ftsmc-sim is
deterministic: fixed seeds, no wall clock; the whole 10 s run takes well
under a second) and its figures must round to the committed ones at the
precision the docs quote them; then every quote must be the committed
figure rounded to the digits it shows. A figure that drifted (code changed,
run-paper not rerun) or a quote edited by hand fails, naming both.

Study: docs/study.md is run-study's committed output (not regenerated here:
1000 runs per law take minutes); the quotes are checked against it through
study_reader.py.

The tolerance of a quote is half a unit of its last digit: "3.8" stands for
[3.75, 3.85], "98" for [97.5, 98.5], "2.45e-4" for [2.445e-4, 2.455e-4].

usage: doc_figures_test.py FTSMC_SIM REPO_ROOT"""
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "..", "host_sim", "scripts"))
import paper_figures  # noqa: E402
import study_reader  # noqa: E402

sim, root = sys.argv[1], sys.argv[2]
bad = []


def half_unit(quoted):
    """Half a unit of the last digit of a quoted number ('3.8', '2.45e-4', '98')."""
    m = re.fullmatch(r"[-+]?(\d+)(?:\.(\d+))?(?:e([-+]?\d+))?", quoted)
    assert m, quoted
    decimals = len(m.group(2) or "")
    exp = int(m.group(3) or 0)
    return 0.5 * 10.0 ** (exp - decimals)


def agrees(quoted, value):
    return abs(float(quoted) - value) <= half_unit(quoted) * (1 + 1e-9)


def quote(path, pattern, values, what):
    """The numbers pattern captures in path must be values (in order)."""
    with open(os.path.join(root, path), encoding="utf-8") as f:
        text = f.read()
    m = re.search(pattern, text)
    if not m:
        bad.append(f"{path}: no quote of {what} (pattern {pattern!r}); reworded? update this test")
        return
    for q, v in zip(m.groups(), values):
        if not agrees(q, v):
            bad.append(f"{path}: {what} quoted as {q}, the committed run says {v:.6g}")
    print(f"{path}: {what}: {', '.join(m.groups())} (committed {', '.join(f'{v:.6g}' for v in values)})")


# ---- paper: re-run each committed case, then the quotes
with open(os.path.join(root, "docs", "paper", "figures.json")) as f:
    committed = json.load(f)["cases"]
if set(committed) != set(paper_figures.CASES):
    bad.append(f"docs/paper/figures.json has cases {sorted(committed)}, run-paper writes {paper_figures.CASES}")
with tempfile.TemporaryDirectory() as tmp:
    for name, fig in committed.items():
        args = fig["command"].split()[1:]
        out = os.path.join(tmp, name + ".json")
        r = subprocess.run([sim] + args + ["--summary-json", out], capture_output=True, text=True)
        if r.returncode not in (0, 1):  # 1: the run faulted, as the printed v = 5 does
            bad.append(f"{name}: `{fig['command']}` exited {r.returncode}: {r.stderr.strip()}")
            continue
        with open(out) as f:
            now = paper_figures.figures(json.load(f), fig["command"])
        # Same sources, same seeds: the re-run must give the committed figures
        # to 4 significant digits (more than any quote shows; a different libm
        # moves the chattering figures in the 6th digit at most).
        for key in ("max_abs_e_tf", "max_abs_e_after_tf", "max_abs_u", "u_jump_at_tf", "max_du_elsewhere"):
            a, b = now[key], fig[key]
            if abs(a - b) > 5e-5 * max(abs(a), abs(b), 1e-300):
                bad.append(f"docs/paper/figures.json is stale: {name} {key} committed {b:.6g}, re-run {a:.6g} "
                           "(rerun host_sim/scripts/run-paper)")
        if now["fault"] != fig["fault"] or now["fault_t_s"] != fig["fault_t_s"]:
            bad.append(f"docs/paper/figures.json is stale: {name} fault {fig['fault']} at {fig['fault_t_s']}, "
                       f"re-run {now['fault']} at {now['fault_t_s']}")
        print(f"{name}: re-ran `{fig['command']}`")

p5, pv, rec = committed["printed_v5"], committed["picked_v"], committed["recommended"]
quote("README.md", r"`max \|\|M0\^-1 d\|\|` is ([\d.]+) / ([\d.]+) rad/s\^2", p5["max_minv_d"],
      "max ||M0^-1 d|| of the printed v = 5")
quote("README.md", r"faults at ([\d.]+) s", [p5["fault_t_s"]], "time of the printed v's fault")
quote("README.md", r"picks `v = ([\d.]+)`", [pv["v"]], "picked v")
quote("README.md", r"error at `tf` is ([\d.e+-]+) rad", [pv["max_abs_e_tf"]], "e(tf) with the picked v")
quote("README.md", r"torque steps by ([\d.]+) N m at `tf`", [pv["u_jump_at_tf"]], "torque step at tf")
quote("README.md", r"chatters by\s+about ([\d.]+) N m per sample", [pv["max_du_elsewhere"]], "chatter per sample")
quote("docs/paper-reproduction.md", r"`e\(tf\) = \[([-\d.e]+), ([-\d.e]+)\] rad`", pv["e_tf"], "e(tf) with v = 19.5")
quote("docs/paper-reproduction.md", r"chatters by ([\d.]+) N m per sample\*\*, with peaks of ([\d.]+) N m",
      [pv["max_du_elsewhere"], pv["max_abs_u"]], "chatter and peak torque at 1 kHz")
quote("docs/paper-reproduction.md",
      r"\| 1 kHz, paper layers \| ([\d.e+-]+) \| ([\d.e+-]+) \| ([\d.e+-]+) \| ([\d.e+-]+) \| ([\d.e+-]+) \|",
      [pv["max_abs_e_tf"], pv["max_abs_e_after_tf"], pv["max_abs_u"], pv["u_jump_at_tf"], pv["max_du_elsewhere"]],
      "row '1 kHz, paper layers'")
quote("docs/paper-reproduction.md",
      r"\| 1 kHz, recommended \| ([\d.e+-]+) \| ([\d.e+-]+) \| ([\d.e+-]+) \| ([\d.e+-]+) \| ([\d.e+-]+) \|",
      [rec["max_abs_e_tf"], rec["max_abs_e_after_tf"], rec["max_abs_u"], rec["u_jump_at_tf"], rec["max_du_elsewhere"]],
      "row '1 kHz, recommended'")

# ---- study: the committed output through the one reader
try:
    st = study_reader.Study(os.path.join(root, "docs", "study.md"))
    baselines = ("ctc-pd", "bl-smc", "ntsmc")  # README: computed-torque PD, boundary-layer SMC, NTSMC alone
    peak, conv, after = "median / p95 peak u [N m]", "converged", "median / p95 max |e| after tf [rad]"
    quote("README.md", r"its median peak is ([\d.]+) N m", [st.mc_figure("no-delay", "ftsmc", peak)],
          "median peak torque without delay")
    if st.mc_figure("no-delay", "ftsmc", "time at the limit") != 0.0:
        bad.append("README.md says the law never touches the limit; docs/study.md says otherwise")
    for law in baselines:
        if st.mc_figure("no-delay", law, peak) != 50.0:
            bad.append(f"README.md says {law} hits the 50 N m limit; docs/study.md median peak "
                       f"{st.mc_figure('no-delay', law, peak)}")
    quote("README.md", r"it converges in ([\d.]+) % of runs", [st.mc_figure("robust", "ftsmc", conv)],
          "converged runs with delay")
    m = re.search(r"against ≥ ([\d.]+) % for each baseline", open(os.path.join(root, "README.md")).read())
    worst = min(st.mc_figure("robust", law, conv) for law in baselines)
    if not m or worst < float(m.group(1)):
        bad.append(f"README.md: baselines converge in >= {m and m.group(1)} %; docs/study.md worst {worst}")
    quote("README.md", r"median error after tf is ([\d.]+) rad against ([\d.]+) rad for the NTSMC alone",
          [st.mc_figure("no-delay", "ftsmc", after), st.mc_figure("no-delay", "ntsmc", after)],
          "median error after tf without delay")
    ev = st.design["evaluation"]
    quote("README.md", r"±50 % needs v > ([\d.]+) \(v = ([\d.]+) with margin 1\.2\)",
          [study_reader.number(ev["v_bound"]), study_reader.number(ev["v (margin 1.2)"])], "gain design over ±50 %")
    quote("README.md", r"v = 19\.5 has margin ([\d.]+) against the worst-case u_d", [st.check_v_margin("19.5")],
          "margin of v = 19.5")
except KeyError as e:
    bad.append(f"docs/study.md: {e}")

# ---- study: README's summary of the delay compensation, from summary.json
try:
    with open(os.path.join(root, "docs", "study", "summary.json")) as f:
        sj = json.load(f)["scenarios"]
    bus, rob = sj["bus"], sj["robust"]
    quote("README.md", r"on the bus in ([\d.]+) %", [100 * bus["ftsmc"]["converged_fraction"]],
          "the paper's law's converged runs on the bus")
    quote("README.md", r"the compensated law converges in ([\d.]+) % of the bus runs \(([\d.]+) % robust\) "
          r"with a median error after tf of ([\d.]+) rad",
          [100 * bus["ftsmc-dc"]["converged_fraction"], 100 * rob["ftsmc-dc"]["converged_fraction"],
           bus["ftsmc-dc"]["median_max_e_after_tf"]], "the compensated law's converged runs and error")
    quote("README.md", r"lowest median peak torque on the bus \(([\d.]+) N m\)", [bus["ftsmc-dc"]["median_peak_u"]],
          "the compensated law's median peak torque on the bus")
    if not bus["ftsmc-dc"]["median_peak_u"] <= min(v["median_peak_u"] for v in bus.values()):
        bad.append("README.md says the compensated law has the lowest median peak torque on the bus; summary.json says otherwise")
    if not (bus["ftsmc-dc"]["median_max_e_after_tf"] <= bus["ftsmc"]["median_max_e_after_tf"]
            and bus["ftsmc-dc"]["converged_fraction"] >= bus["ftsmc"]["converged_fraction"]):
        bad.append("README.md says the compensated law is no worse than without compensation on the bus; "
                   "summary.json says otherwise")
    if not (rob["ftsmc-dc"]["converged_fraction"] < rob["ftsmc"]["converged_fraction"]):
        bad.append("README.md says the compensated law is behind the uncompensated one in the robust scenario; "
                   "summary.json says otherwise")
except (KeyError, OSError) as e:
    bad.append(f"docs/study/summary.json: {e}")

for b in bad:
    print("FAIL:", b, file=sys.stderr)
sys.exit(1 if bad else 0)
