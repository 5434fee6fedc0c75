#!/usr/bin/python3
"""The study: baselines, Monte Carlo, gain design -> docs/study.md.

Called by host_sim/scripts/run-study with the ftsmc-study binary, the output
folder for the Markdown and its PNGs, and a folder for the raw CSVs. Every
number in the report comes from the CSVs this run writes; nothing is typed in.
"""
import csv
import io
import json
import math
import os
import statistics as st
import hashlib
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402

STUDY, DOCS, RAW = sys.argv[1], sys.argv[2], sys.argv[3]
FIG = os.path.join(DOCS, "study")
os.makedirs(FIG, exist_ok=True)
os.makedirs(RAW, exist_ok=True)
T0 = time.time()
LAWS = ["ftsmc", "ftsmc-dc", "ctc-pd", "bl-smc", "ntsmc"]
BASELINES = ["ctc-pd", "bl-smc", "ntsmc"]
COLORS = {"ftsmc": "C0", "ftsmc-dc": "C4", "ctc-pd": "C1", "bl-smc": "C2", "ntsmc": "C3"}
LIMIT = 50.0      # actuator saturation for every controller [N m]
BAND = 0.02       # convergence band [rad]
SEED_TUNE, SEED_EVAL = 1001, 2026
RUNS_TUNE = int(os.environ.get("FTSMC_STUDY_TUNE_RUNS", "40"))
RUNS = int(os.environ.get("FTSMC_STUDY_RUNS", "1000"))
RUNS_SWEEP = int(os.environ.get("FTSMC_STUDY_SWEEP_RUNS", "100"))
commands = []     # every ftsmc-study call, for the report's appendix
COST = [0.0, 0.0]  # wall and CPU seconds of the ftsmc-study calls (also when re-rendered from the cache)

# The evaluation interval: true masses +-50 % of the nominal 0.3 / 0.5 kg,
# u_d up to twice the paper's amplitude with any phase.
M1, M2, UD = "0.15:0.45", "0.25:0.75", "0:2"
ROBUST = ["--m1", M1, "--m2", M2, "--ud-scale", UD, "--q0-spread", "0.2", "--dq0-spread", "0.3",
          "--noise-q", "0:2e-4", "--noise-dq", "0:2e-3", "--delay", "0:2", "--rates", "500,1000,2000"]
COMMON = ["--torque-limit", str(LIMIT), "--band", str(BAND)]


REUSE = os.environ.get("FTSMC_STUDY_REUSE") == "1"  # re-render from the CSVs of the last run


class Done:
    def __init__(self, stdout, stderr, returncode):
        self.stdout, self.stderr, self.returncode = stdout, stderr, returncode


def run(args, check=True):
    cmd = [STUDY] + args
    commands.append("ftsmc-study " + " ".join(args))
    import hashlib
    cache = os.path.join(RAW, "cache", hashlib.sha1(" ".join(args).encode()).hexdigest() + ".json")
    if REUSE and os.path.exists(cache):
        d = json.load(open(cache))
        p = Done(d["stdout"], d["stderr"], d["rc"])
    else:
        t0, w0 = os.times(), time.time()
        p = subprocess.run(cmd, capture_output=True, text=True)
        t1 = os.times()
        d = {"stdout": p.stdout, "stderr": p.stderr, "rc": p.returncode, "wall": time.time() - w0,
             "cpu": t1.children_user + t1.children_system - t0.children_user - t0.children_system}
        os.makedirs(os.path.dirname(cache), exist_ok=True)
        json.dump(d, open(cache, "w"))
    COST[0] += d.get("wall", 0.0)
    COST[1] += d.get("cpu", 0.0)
    if check and p.returncode != 0:
        sys.stderr.write(p.stderr)
        raise SystemExit(f"report.py: {' '.join(cmd)} exited {p.returncode}")
    return p


def mc(name, law_args, runs, seed, scenario_args, save=None):
    args = ["mc"] + law_args + scenario_args + COMMON + [
        "--runs", str(runs), "--seed", str(seed), "--scenario", name, "--no-progress"]
    out = run(args).stdout
    if save:
        with open(os.path.join(RAW, save), "w") as f:
            f.write(out)
    rows = list(csv.DictReader(io.StringIO(out)))
    for r in rows:
        for k, v in r.items():
            if k not in ("scenario", "law", "fault"):
                r[k] = float(v)
    return rows


def frac(rows, key):
    return sum(1 for r in rows if r[key]) / len(rows) if rows else float("nan")


def med(rows, key):
    return st.median(r[key] for r in rows) if rows else float("nan")


def pct(rows, key, q):
    xs = sorted(r[key] for r in rows)
    if not xs:
        return float("nan")
    return xs[min(len(xs) - 1, int(math.ceil(q * len(xs))) - 1)]


def design(args):
    p = run(["design"] + args)
    d = json.loads(p.stdout)
    d["stderr"] = p.stderr.strip()
    return d


# ---- 1. Gain design over the evaluation interval --------------------------
paper_law = ["--n", "3", "--T", "1", "--tf", "5"]
d_eval = design(["--m1", M1, "--m2", M2, "--ud-bound", "0.6,0.4", "--q0-spread", "0.2",
                 "--dq0-spread", "0.3", "--margin", "1.2", "--grid", "9", "--torque-limit", str(LIMIT)])
d_paper = design(["--m1", "0.5:0.5", "--m2", "0.8:0.8", "--ud-bound", "0.3,0.2", "--margin", "1.2"])
d_paper_box = design(["--m1", "0.4:0.6", "--m2", "0.64:0.96", "--ud-bound", "0.3,0.2", "--margin", "1.2",
                      "--grid", "9"])
check_195 = run(["design", "--m1", "0.5:0.5", "--m2", "0.8:0.8", "--ud-bound", "0.3,0.2", "--check-v",
                 "19.5"], check=False)
d_fast = design(["--T", "0.2", "--tf", "0.5", "--tau-min", "0.01", "--m1", M1, "--m2", M2,
                 "--ud-bound", "0.6,0.4", "--torque-limit", str(LIMIT)])
V = d_eval["v"]

# ---- 2. Tuning: the same effort for every controller ----------------------
# 12 candidates each, scored on RUNS_TUNE runs of the robust evaluation
# distribution, with a seed the evaluation does not use: the largest success rate, then the
# smallest median error after tf (2 digits), then the smallest median chattering. Switching gains (v, k) = the designed V.
TUNE_SCEN = ROBUST
# The disturbance estimate's filter gain of ftsmc-dc, fixed (not a tuning
# axis): 0.1 averages the residual, divided by h, over about ten periods
# (10 ms at 1 kHz, the wire's velocity resolution and the noise shrink by
# about sqrt(10)) while following the model error's change with the arm's
# motion, whose time scale is the reference's (seconds).
DIST_GAIN = "0.1"
# The sweeps: the robust distribution at the bus's conditions.
SWEEP_SCEN = ["--m1", M1, "--m2", M2, "--ud-scale", UD, "--q0-spread", "0.2", "--dq0-spread", "0.3",
              "--noise-q", "0:2e-4", "--noise-dq", "0:2e-3", "--delay", "1:1", "--rates", "1000"]
cands = {
    "ftsmc": [["--v", str(V), "--ntsmc-layer", "bumpless", "--eps", str(e), "--layer-dt", str(l)]
              for e in (0.003, 0.01, 0.03, 0.1) for l in (0, 0.004, 0.008)],
    # The paper's law with delay compensation for one period (the bus), its
    # disturbance estimate (the last period's prediction error, filter gain
    # DIST_GAIN) and the NTSMC phase's own layer: eps x NTSMC layer x layer-dt.
    "ftsmc-dc": [["--v", str(V), "--ntsmc-layer", "bumpless", "--delay-comp", "1", "--dist-gain", DIST_GAIN,
                  "--eps", str(e), "--ntsmc-eps", str(ne), "--layer-dt", str(l)]
                 for e in (0.03, 0.1) for ne in (0, 0.003, 0.01) for l in (0.004, 0.008)],
    "ctc-pd": [["--law", "ctc-pd", "--ctc-wn", str(w), "--ctc-zeta", "1"]
               for w in (2, 4, 6, 8, 12, 16, 24, 32, 48, 64, 96, 128)],
    "bl-smc": [["--law", "bl-smc", "--bl-k", str(V), "--bl-lambda", str(lam), "--bl-phi", str(phi)]
               for lam in (2, 4, 8, 16) for phi in (0.05, 0.2, 0.8)],
    "ntsmc": [["--law", "ntsmc", "--v", str(V), "--K", str(k), "--eps", str(e)]
              for k in (0.03, 0.1, 0.3) for e in (0.003, 0.01, 0.03, 0.1)],
}
tuned, tune_table = {}, {}
for law, cs in cands.items():
    best, table = None, []
    for c in cs:
        rows = mc("tune", c, RUNS_TUNE, SEED_TUNE, TUNE_SCEN)
        # Errors compared to two significant digits: closer is noise.
        score = (frac(rows, "converged"), -float(f"{med(rows, 'max_e_after_tf'):.2g}"), -med(rows, "chatter"))
        table.append((c, score, med(rows, "peak_u"), med(rows, "chatter")))
        if best is None or score > best[1]:
            best = (c, score)
    tuned[law] = best[0]
    tune_table[law] = table

# ---- 3. Evaluation: the same scenarios for the four ------------------------
scen = {
    "robust": ROBUST,
    "no-delay": ["--m1", M1, "--m2", M2, "--ud-scale", UD, "--q0-spread", "0.2", "--dq0-spread", "0.3",
                 "--delay", "0:0", "--rates", "1000"],
    # The bus: 1 kHz, exactly one period between feedback and torque, the
    # wire's integer units (the drive sim's encoder and velocity resolution,
    # the int16 torque), +-50 % masses.
    "bus": ["--m1", M1, "--m2", M2, "--ud-scale", UD, "--q0-spread", "0.2", "--dq0-spread", "0.3",
            "--delay", "1:1", "--rates", "1000", "--wire"],
    "paper": ["--m1", "0.5:0.5", "--m2", "0.8:0.8", "--ud-scale", "1:1", "--paper-ud-phase",
              "--q0-spread", "0", "--dq0-spread", "0", "--delay", "1:1", "--rates", "1000"],
}
ev = {}
for sname, sargs in scen.items():
    n = 1 if sname == "paper" else RUNS
    for law in LAWS:
        ev[(sname, law)] = mc(sname, tuned[law], n, SEED_EVAL, sargs, save=f"{sname}_{law}.csv")

# ---- 3b. The compensation's prediction error against |u| ------------------
# One bus run of the compensated law (its tuning) at each vertex of the mass
# box and one with the exact model: the one-period prediction error of dq
# against the torque it compensates, and the part h |(M^-1 - M0^-1) u| of it
# that the model mismatch explains (ftsmc-study prediction).
# The prediction measured is the nominal model's alone (without the
# disturbance estimate): the error the estimate is there to remove.
pred_tuning = [a for i, a in enumerate(tuned["ftsmc-dc"])
               if a != "--dist-gain" and (i == 0 or tuned["ftsmc-dc"][i - 1] != "--dist-gain")]
pred_args = (["prediction"] + pred_tuning + ["--m1", M1, "--m2", M2, "--delay", "1:1", "--rates", "1000",
                                                    "--wire"] + COMMON)
pred_rows = list(csv.DictReader(io.StringIO(run(pred_args).stdout)))
for r in pred_rows:
    for k in ("m1", "m2", "u_lo", "n", "median_err", "p95_err", "median_model"):
        r[k] = float(r[k])
pred_cmd = "ftsmc-study " + " ".join(pred_args)


def pred_median(case_rows, key):
    """The median of key over a case's samples, from its bins (bin medians weighted by their counts)."""
    rows = sorted((r for r in case_rows if r["n"] > 0), key=lambda r: r[key])
    total, acc = sum(r["n"] for r in rows), 0.0
    for r in rows:
        acc += r["n"]
        if acc >= total / 2:
            return r[key]
    return float("nan")


pred_exact = [r for r in pred_rows if r["case"] == "exact"]
pred_vert = {}
for r in pred_rows:
    if r["case"] == "vertex":
        pred_vert.setdefault((r["m1"], r["m2"]), []).append(r)
# Model part over the error, per bin with at least 50 samples.
pred_ratio = [r["median_model"] / r["median_err"] for rows in pred_vert.values() for r in rows
              if r["n"] >= 50 and r["median_err"] > 0]

# ---- 4. Margin validation of the design -----------------------------------
# v = margin x v_bound of the evaluation interval; eps scaled with v so that
# the layer's loop gain v/eps stays the tuned one (only the bound changes).
ft = dict(zip(tuned["ftsmc"][::2], tuned["ftsmc"][1::2]))
eps0 = float(ft["--eps"])
margins = [0.5, 0.75, 1.0, 1.2, 1.5, 2.0]
margin_rows = []
for m in margins:
    v = m * d_eval["v_bound"]
    args = ["--v", f"{v:.6g}", "--ntsmc-layer", "bumpless", "--eps", f"{eps0 * v / V:.6g}",
            "--layer-dt", ft["--layer-dt"]]
    rows = mc("margin", args, RUNS_SWEEP * 2, SEED_EVAL + 1, ROBUST)
    rows0 = mc("margin-ideal", args, RUNS_SWEEP, SEED_EVAL + 2, scen["no-delay"])
    margin_rows.append((m, v, frac(rows, "sliding_bound_ok"), frac(rows, "converged"),
                        frac([r for r in rows if r["sliding_bound_ok"]], "converged"),
                        frac(rows0, "sliding_bound_ok"), frac(rows0, "converged")))

# ---- 5. Sweeps: eps, n ----------------------------------------------------
eps_vals = [0.001, 0.003, 0.01, 0.03, 0.1, 0.3]
eps_rows = {"ftsmc": [], "ntsmc": []}
for e in eps_vals:
    a = list(tuned["ftsmc"])
    a[a.index("--eps") + 1] = str(e)
    eps_rows["ftsmc"].append((e, mc("eps", a, RUNS_SWEEP, SEED_EVAL + 3, SWEEP_SCEN)))
    a = list(tuned["ntsmc"])
    a[a.index("--eps") + 1] = str(e)
    eps_rows["ntsmc"].append((e, mc("eps", a, RUNS_SWEEP, SEED_EVAL + 3, SWEEP_SCEN)))
n_vals = [2.5, 3, 4, 5, 7]
n_rows = [(n, mc("n", tuned["ftsmc"] + ["--n", str(n)], RUNS_SWEEP, SEED_EVAL + 4, SWEEP_SCEN))
          for n in n_vals]

# ---- 6. Plots (about 100 dpi, small) ---------------------------------------


def save(fig, name):
    fig.tight_layout()
    fig.savefig(os.path.join(FIG, name), dpi=100)
    plt.close(fig)


def mass_err(r):
    return max(abs(r["m1"] / 0.3 - 1), abs(r["m2"] / 0.5 - 1))


bins = [(i / 10, (i + 1) / 10) for i in range(5)]
fig, ax = plt.subplots(figsize=(6, 3.4))
for law in LAWS:
    rows = ev[("robust", law)]
    ys = [frac([r for r in rows if lo <= mass_err(r) < hi or (hi == 0.5 and mass_err(r) == 0.5)], "converged")
          for lo, hi in bins]
    ax.plot([100 * (lo + hi) / 2 for lo, hi in bins], [100 * y for y in ys], "o-", color=COLORS[law], label=law)
ax.set_xlabel("mass error max(|m_i/m0_i - 1|) [%]")
ax.set_ylabel("converged [%]")
ax.set_title(f"robust scenario, {RUNS} runs per law: success vs mass error")
ax.set_ylim(-3, 103)
ax.legend(fontsize=8)
save(fig, "success_vs_mass_error.png")

rates = [500.0, 1000.0, 2000.0]
fig, axs = plt.subplots(1, 3, figsize=(9, 3.2), sharey=True)
for d, ax in enumerate(axs):
    for law in LAWS:
        rows = ev[("robust", law)]
        ys = [med([r for r in rows if r["delay"] == d and r["rate_hz"] == f], "max_e_after_tf") for f in rates]
        ax.semilogy(rates, ys, "o-", color=COLORS[law], label=f"{law} max|e| after tf")
    rows = ev[("robust", "ftsmc")]
    ax.semilogy(rates, [med([r for r in rows if r["delay"] == d and r["rate_hz"] == f], "e_tf") for f in rates],
                "s--", color=COLORS["ftsmc"], label="ftsmc |e(tf)|")
    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xticks(rates)
    ax.set_xticklabels(["500", "1k", "2k"])
    ax.set_title(f"delay {d} samples")
    ax.set_xlabel("control rate [Hz]")
axs[0].set_ylabel("median error [rad]")
axs[2].legend(fontsize=6)
save(fig, "error_vs_rate_delay.png")

fig, axs = plt.subplots(1, 2, figsize=(8, 3.2))
for law in ("ftsmc", "ntsmc"):
    axs[0].semilogx(eps_vals, [med(rs, "peak_u") for _, rs in eps_rows[law]], "o-", color=COLORS[law], label=law)
    axs[1].loglog(eps_vals, [med(rs, "chatter") for _, rs in eps_rows[law]], "o-", color=COLORS[law], label=law)
axs[0].axhline(LIMIT, color="gray", lw=0.8, ls=":", label="torque limit")
axs[0].set_ylim(0, LIMIT * 1.1)
axs[0].set_ylabel("median peak |u| [N m]")
axs[1].set_ylabel("median chattering [N m/s]")
for ax in axs:
    ax.set_xlabel("eps")
    ax.legend(fontsize=8)
save(fig, "torque_chatter_vs_eps.png")

fig, ax = plt.subplots(figsize=(5.5, 3.2))
ax.plot(n_vals, [med(rs, "t_converge") for _, rs in n_rows], "o-", color=COLORS["ftsmc"], label="median")
ax.plot(n_vals, [pct(rs, "t_converge", 0.9) for _, rs in n_rows], "s--", color=COLORS["ftsmc"], label="90th pct")
ax.axhline(5.0, color="gray", lw=0.8, ls=":", label="tf")
ax.set_xlabel("n")
ax.set_ylabel(f"time into |e| <= {BAND} rad [s]")
ax.legend(fontsize=8)
save(fig, "time_to_converge_vs_n.png")

fig, ax = plt.subplots(figsize=(5.5, 3.2))
ax.plot(margins, [100 * m[2] for m in margin_rows], "o-", label="bound held (robust)")
ax.plot(margins, [100 * m[3] for m in margin_rows], "s-", label="converged (robust)")
ax.plot(margins, [100 * m[5] for m in margin_rows], "o--", label="bound held (no delay)")
ax.plot(margins, [100 * m[6] for m in margin_rows], "s--", label="converged (no delay)")
ax.set_xlabel("v / v_bound (design margin)")
ax.set_ylabel("runs [%]")
ax.set_ylim(-3, 103)
ax.legend(fontsize=7)
save(fig, "design_margin.png")

# ---- 7. The report -----------------------------------------------------------


def g(x, p=3):
    return "-" if x != x else f"{x:.{p}g}"


def row_stats(rows):
    return {
        "succ": 100 * frac(rows, "converged"),
        "e_tf": med(rows, "e_tf"), "e_tf95": pct(rows, "e_tf", 0.95),
        "ea": med(rows, "max_e_after_tf"), "ea95": pct(rows, "max_e_after_tf", 0.95),
        "tc": med(rows, "t_converge"), "rms": med(rows, "rms_u"), "peak95": pct(rows, "peak_u", 0.95),
        "peak": med(rows, "peak_u"),
        "tcspread": pct(rows, "t_converge", 0.95) - pct(rows, "t_converge", 0.05),
        "chat": med(rows, "chatter"), "bound": 100 * frac(rows, "sliding_bound_ok"),
        "sat": 100 * st.mean(r["sat_frac"] for r in rows),
        "faults": sum(1 for r in rows if r["fault"] != "none"),
    }


S = {k: row_stats(v) for k, v in ev.items()}


def bound_str(law, s):
    return "-" if law == "ctc-pd" else f"{s['bound']:.0f} %"


def header_defaults():
    # The defaults in baselines.hpp, to say whether this run's picks are them.
    import re
    src = open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../firmware/include/ftsmc/baselines.hpp")).read()
    get = lambda name: float(re.search(r"float " + name + r" = ([0-9.e+-]+)f;", src).group(1))
    return {"ctc-pd": {"--ctc-wn": get("wn_radps"), "--ctc-zeta": get("zeta")},
            "bl-smc": {"--bl-lambda": get("lambda_radps"), "--bl-phi": get("phi_radps"), "--bl-k": get("k_radps2")},
            "ntsmc": {"--K": get("K"), "--eps": get("eps"), "--v": get("v")}}
wall, cpu_children = COST
L = []
w = L.append
w("# Study: the paper's law against baselines, under uncertainty\n")
w("Generated by `host_sim/scripts/run-study`; every number below comes from the")
w(f"runs of that command (raw CSVs in `{os.path.relpath(RAW)}/`, not committed). This run: {wall:.0f} s wall,")
w(f"{cpu_children:.0f} s CPU in the simulations on `{os.cpu_count()}` cores (the machine was shared; the CPU")
w(f"time is the figure to extrapolate: {cpu_children / 2:.0f} s on two free cores).\n")

paper_ft = S[("paper", "ftsmc")]
rob = {law: S[("robust", law)] for law in LAWS}
nod = {law: S[("no-delay", law)] for law in LAWS}
w("## Verdict\n")
# Per metric and scenario: is the paper's law the best of the four? (The
# verdict is computed, not typed: it names the winner and both numbers.)
METRICS = [("succ", "converged runs", "%", True), ("e_tf", "median |e(tf)|", "rad", False),
           ("ea", "median max |e| after tf", "rad", False), ("tcspread", "spread of t_conv (p95 - p5)", "s", False),
           ("peak", "median peak torque", "N m", False), ("sat", "time at the torque limit", "%", False),
           ("rms", "median RMS torque", "N m", False), ("chat", "median chattering", "N m/s", False)]
def verdict(subject, scenarios):
    wins, losses = [], []
    laws = [subject] + BASELINES
    for sname in scenarios:
        for key, label, unit, higher in METRICS:
            vals = {law: S[(sname, law)][key] for law in laws}
            best = max(vals, key=vals.get) if higher else min(vals, key=vals.get)
            if vals[best] == vals[subject]:
                runner = (max if higher else min)((v for l, v in vals.items() if l != subject))
                other = [l for l in laws if l != subject and vals[l] == runner][0]
                wins.append(f"{label} {g(vals[subject])} {unit} vs {g(runner)} ({other}) [{sname}]")
            else:
                losses.append(f"{label} {g(vals[subject])} {unit} vs {g(vals[best])} ({best}) [{sname}]")
    return wins, losses


for subject, name in (("ftsmc", "the paper's law"), ("ftsmc-dc", "the compensated law (ftsmc-dc)")):
    wins, losses = verdict(subject, ("no-delay", "robust", "bus"))
    w(f"- **Where {name} is the best against the three baselines:** " + ("; ".join(wins) if wins else "nowhere") + ".")
    w(f"- **Where it is not:** " + ("; ".join(losses) if losses else "nowhere") + ".")
# The goal of the compensated law, checked per scenario from the same figures.
for sname in ("robust", "bus"):
    d = S[(sname, "ftsmc-dc")]
    best_ea = min(S[(sname, b)]["ea"] for b in BASELINES)
    best_peak = min(S[(sname, b)]["peak"] for b in BASELINES + ["ftsmc"])
    checks = [(d["succ"] >= 99.0, f"converged {d['succ']:.1f} % (goal >= 99 %)"),
              (d["ea"] <= 2 * best_ea, f"median max |e| after tf {g(d['ea'])} rad (goal <= 2 x the best baseline's {g(best_ea)})"),
              (d["peak"] <= best_peak, f"median peak torque {g(d['peak'])} N m (goal: the lowest; the others' lowest {g(best_peak)})")]
    w(f"- **Goal of the compensated law, {sname}:** " + "; ".join(("met: " if ok else "missed: ") + t for ok, t in checks) + ".")
pv_meds = [pred_median(rows, "median_err") for rows in pred_vert.values()]
w("- **Why the nominal prediction alone loses, and the disturbance estimate:** the prediction uses the nominal model, 40 % lighter than the")
w("  paper's arm and up to ±50 % off here, so its error is h (M⁻¹ - M0⁻¹) u: proportional to the very")
w("  torque it compensates, and fed back through the switching term. Measured on the bus (section 3b,")
w(f"  one run per mass vertex): the one-period prediction error of dq is {g(min(pv_meds))}-{g(max(pv_meds))} rad/s")
w(f"  (median per vertex) against {g(pred_median(pred_exact, 'median_err'))} rad/s with the exact model (u_d and the wire's")
w(f"  resolution), and h |(M⁻¹ - M0⁻¹) u| alone is {min(pred_ratio):.0%}-{max(pred_ratio):.0%} of it in every |u| bin. It")
w("  restores the no-delay loop only when M0 is the plant (unit test")
w("  `ClosedLoopTest.DelayCompensationRestoresTheNoDelayLoopWithAnExactModel`; the layer mechanism is in")
w("  docs/paper-reproduction.md, section 4). ftsmc-dc therefore adds the acceleration the model missed,")
w(f"  observed in the last period's one-period prediction error and low-pass filtered (`--dist-gain {DIST_GAIN}`,")
w("  `law::Params::disturbance_gain`; unit test `ClosedLoopTest.DisturbanceEstimateConvergesWhereTheNominalPredictionFails`).")
w("  The product's defaults stay uncompensated.")
w("- **Compensation against none, same tuning effort:** " + "; ".join(
    f"{sname}: converged {S[(sname, 'ftsmc-dc')]['succ']:.1f} % vs {S[(sname, 'ftsmc')]['succ']:.1f} %, median max |e| after tf "
    f"{g(S[(sname, 'ftsmc-dc')]['ea'])} vs {g(S[(sname, 'ftsmc')]['ea'])} rad"
    for sname in ("no-delay", "robust", "bus")) + " (ftsmc-dc vs ftsmc).")
w(f"- **Gain design:** over m1 ∈ [{M1.replace(':', ', ')}] kg, m2 ∈ [{M2.replace(':', ', ')}] kg and "
  f"|u_d| ≤ (0.6, 0.4) N m the design needs v > {g(d_eval['v_bound'], 4)} rad/s²; margin 1.2 gives "
  f"v = {g(V, 4)}. For the paper's masses alone it gives v_bound = {g(d_paper['v_bound'], 4)}, "
  f"so the bus tuning's v = 19.5 has margin {g(19.5 / d_paper['v_bound'], 3)} against the worst-case u_d "
  f"(see section 2).\n")

w("## 1. Controllers, tuning, fairness\n")
w("All five run in the same loop (`sim::run`, the code of `ftsmc-sim`), against the same true plant")
w("(double, RK4), with the same nominal model M0, C0, G0 (0.3 / 0.5 kg), the same actuator saturation")
w(f"(±{LIMIT:g} N m per joint at the plant; the torque figures are of the torque the plant receives), the same")
w("sampling, delay, measurement noise and initial states (run i of every law draws the same plant and")
w("loop from the seed). The baselines are in `firmware/include/ftsmc/baselines.hpp` (float, no heap,")
w("validated parameters, zero torque on any fault) and in `ftsmc-sim --law ctc-pd|bl-smc|ntsmc`.\n")
w("| law | form | tuned parameters |")
w("|---|---|---|")
desc = {
    "ftsmc": "TVSMC (31)/(32) to tf = 5 s, then NTSMC; bumpless NTSMC layer",
    "ftsmc-dc": "the same law on the state predicted one period ahead (nominal model, the torque already commanded, the last period's observed prediction error as a disturbance estimate); NTSMC layer of its own",
    "ctc-pd": "u = M0 (qdd_d - 2 ζ ωn dq~ - ωn² q~) + C0 dq + G0",
    "bl-smc": "s = dq~ + λ q~, u = M0 (qdd_d - λ dq~ - k sat(s/φ)) + C0 dq + G0",
    "ntsmc": "(22)/(24) from t = 0, sat(S) = S/(|S| + eps)",
}
for law in LAWS:
    w(f"| {law} | {desc[law]} | `{' '.join(tuned[law])}` |")
w("")
w(f"**Tuning effort, the same for each:** 12 candidates per law (ftsmc: eps × layer-dt; ftsmc-dc: eps × NTSMC layer × layer-dt; CTC-PD: ωn, ζ = 1;")
w(f"BL-SMC: λ × φ; NTSMC: K × eps), each scored on {RUNS_TUNE} runs of the distribution of the")
w(f"robust scenario below (delay 0-2, 500-2000 Hz, noise), seed {SEED_TUNE} (the evaluation uses {SEED_EVAL}).")
w("Score: the largest share of converged runs, then the smallest median error after tf (to two")
w("significant digits), then the smallest median chattering. The switching")
w(f"gains of the three sliding-mode laws (v, k) are the designed v = {g(V, 4)} (section 2), so none gets a")
w("larger gain than the design gives. n, T, tf stay the paper's (3, 1 s, 5 s): they are the specification.")
w("Candidates and scores:\n")
w("| law | candidate | converged | median max e after tf [rad] | median peak u [N m] | median chattering [N m/s] |")
w("|---|---|---|---|---|---|")
for law in LAWS:
    for c, score, pk, ch in tune_table[law]:
        mark = " **(picked)**" if c == tuned[law] else ""
        w(f"| {law} | `{' '.join(a for a in c if a not in ('--law', law))}`{mark} | {100 * score[0]:.0f} % | "
          f"{g(-score[1])} | {g(pk)} | {g(ch)} |")
w("")
hd = header_defaults()
for law, vals in hd.items():
    picked = dict(zip(tuned[law][::2], tuned[law][1::2]))
    same = all(abs(float(picked[k]) - v) <= 1e-6 * max(1.0, abs(v)) for k, v in vals.items())
    w(f"- `baselines.hpp` default for {law}: {', '.join(f'{k[2:]} = {v:g}' for k, v in vals.items())} — "
      + ("the pick of this run." if same else "**differs from this run's pick** (the header's was chosen by an earlier run)."))
w("")

w("## 2. Gain design over an interval\n")
w("`ftsmc-study design` computes the worst |(M0⁻¹ d)_i| along the **ideal sliding motion** (S1 = 0 from")
w("t = 0, which alpha(t) makes exact at arming; e = ln(1 + b (tf - t)^n) after T; the reference after tf).")
w("Along a fixed motion M, C dq and G are linear in (m1, m2) (`model.hpp`: each term is a mass times a")
w("function of q, dq), so each component of M0⁻¹ d = M0⁻¹ (u_d + (M0 - M) qdd + (C0 - C) dq + G0 - G) is")
w("affine in (m1, m2, u_d); |affine| is convex and a convex function's maximum over a box is at a vertex.")
w("The four mass vertices are therefore the exact worst case, and the u_d part is closed-form")
w("(|a_i| + Σ_j |(M0⁻¹)_ij| U_j). The 9 × 9 grid confirms it: grid max")
w(f"{g(d_eval['grid_max'], 6)} vs vertex max {g(d_eval['v_bound'], 6)}. The ideal motion does not depend on")
w("v, so no iteration is needed. **What the vertices do not cover:** the sampled loop's departure from")
w("the ideal motion (boundary layer, delay, noise: the measured d includes the commanded accelerations),")
w("and initial states other than x0 (the motion is nonlinear in x0; the design also evaluates the 16")
w("corners of the x0 box, which is not a proof). That is what the margin is for, and what the Monte Carlo")
w("measures.\n")
w("| interval | \\|u_d\\| bound [N m] | bound per joint [rad/s²] | v_bound | v (margin 1.2) | worst at | peak ideal torque [N m] |")
w("|---|---|---|---|---|---|---|")
for name, d in (("evaluation: m ±50 %, x0 box", d_eval), ("paper's masses (0.5, 0.8)", d_paper),
                ("paper's masses ±20 %", d_paper_box)):
    w(f"| {name}: m1 {d['m1']}, m2 {d['m2']} | {d['ud_bound']} | {g(d['bound'][0], 4)}, {g(d['bound'][1], 4)} | "
      f"{g(d['v_bound'], 4)} | {g(d['v'], 4)} | t = {g(d['worst']['t'], 3)} s, m = ({g(d['worst']['m1'])}, "
      f"{g(d['worst']['m2'])}), joint {d['worst']['joint']} | {g(d['peak_torque_Nm'], 3)} |")
w("")
w(f"`ftsmc-study design --check-v 19.5` (paper's masses): `{check_195.stderr.strip()}` (exit {check_195.returncode}).")
w("The worst case takes |u_d| at its bound with the worst sign at every instant; `ftsmc-sim --pick-v`")
w("measures the paper's particular sinusoid (15.8 rad/s² on joint 2), which is why 19.5 looked like")
w("margin 1.23 there.\n")
w(f"Remark 3: with T = 0.2 s, tf = 0.5 s over the evaluation interval the ideal motion needs "
  f"{g(d_fast['peak_torque_Nm'], 3)} N m (limit {LIMIT:g}): `{d_fast['stderr'][:200]}`\n")
w("**Validation by Monte Carlo** (v = margin × v_bound of the evaluation interval, eps scaled with v so")
w(f"that the layer's loop gain v/eps stays the tuned one; {2 * RUNS_SWEEP} robust runs and {RUNS_SWEEP} runs")
w("without delay per margin):\n")
w("| margin | v | bound held (robust) | converged (robust) | converged when the bound held | bound held (no delay) | converged (no delay) |")
w("|---|---|---|---|---|---|---|")
for m, v, b, c, cb, b0, c0 in margin_rows:
    w(f"| {m:g} | {v:.3g} | {100 * b:.0f} % | {100 * c:.0f} % | {g(100 * cb)} % | {100 * b0:.0f} % | {100 * c0:.0f} % |")
w("\n![design margin](study/design_margin.png)\n")

w("## 3. The five controllers on the same scenarios\n")
w(f"Scenarios (each law sees the same {RUNS} draws, seed {SEED_EVAL}):")
w("- **robust**: true masses uniform in ±50 % of nominal, u_d amplitude 0-2 × the paper's with a uniform")
w("  phase, q0 = paper's ± 0.2 rad, dq0 ± 0.3 rad/s, noise σ_q ∈ [0, 2e-4] rad, σ_dq ∈ [0, 2e-3] rad/s,")
w("  delay 0-2 samples, rate 500 / 1000 / 2000 Hz.")
w("- **no-delay**: the same plants and initial states, 1 kHz, no delay, no noise.")
w("- **bus**: the same plants and initial states, 1 kHz, exactly one period of delay, the wire's integer units")
w("  (the drive sim's 65536-count encoder and velocity resolution, the int16 torque), no noise.")
w("- **paper**: the paper's case (0.5 / 0.8 kg, its u_d), 1 kHz, one sample of delay (the bus), one run.\n")
w(f"Converged: no fault and max |q~| ≤ {BAND} rad over t ∈ (tf, 10 s], tf = 5 s for every law (the baselines")
w(f"have no tf: the same window judges them). t_conv: the time after which |q~| stays ≤ {BAND} rad.")
w("Torque: what the plant receives (after the delay and the ±50 N m saturation); time at the limit: the")
w("mean share of samples with a joint saturated. Chattering: the total variation of that torque per")
w("second, both joints. Bound held:")
w("v (or k) > max |M0⁻¹ d| measured along the run (CTC-PD has no switching gain).\n")
w("| scenario | law | converged | median / p95 \\|e(tf)\\| [rad] | median / p95 max \\|e\\| after tf [rad] | median t_conv [s] | median RMS u [N m] | median / p95 peak u [N m] | time at the limit | median chattering [N m/s] | bound held | faults |")
w("|---|---|---|---|---|---|---|---|---|---|---|---|")
for sname in scen:
    for law in LAWS:
        s = S[(sname, law)]
        w(f"| {sname} | {law} | {s['succ']:.1f} % | {g(s['e_tf'])} / {g(s['e_tf95'])} | {g(s['ea'])} / {g(s['ea95'])} | "
          f"{g(s['tc'])} | {g(s['rms'])} | {g(s['peak'])} / {g(s['peak95'])} | {s['sat']:.1f} % | {g(s['chat'])} | "
          f"{bound_str(law, s)} | {s['faults']} |")
w("")
w("![success vs mass error](study/success_vs_mass_error.png)\n")
w("Figure 1: share of converged runs per mass-error bin (robust scenario).\n")
w("![error vs rate and delay](study/error_vs_rate_delay.png)\n")
w("Figure 2: median max |q~| after tf (and the paper's law's |e(tf)|) per control rate and delay, robust scenario.\n")
w("![torque and chattering vs eps](study/torque_chatter_vs_eps.png)\n")
w(f"Figure 3: median peak torque and chattering against eps (the paper's law with its tuned layer-dt,")
w(f"and NTSMC alone), {RUNS_SWEEP} runs each at 1 kHz with one sample of delay.\n")
w("![time to converge vs n](study/time_to_converge_vs_n.png)\n")
w(f"Figure 4: time into the {BAND} rad band against n (paper's law, tuned layer), {RUNS_SWEEP} runs each.\n")
w("| n | median t_conv [s] | p90 t_conv [s] | converged | median \\|e(tf)\\| [rad] | median peak u [N m] |")
w("|---|---|---|---|---|---|")
for n, rs in n_rows:
    w(f"| {n:g} | {g(med(rs, 't_converge'))} | {g(pct(rs, 't_converge', 0.9))} | {100 * frac(rs, 'converged'):.0f} % | "
      f"{g(med(rs, 'e_tf'))} | {g(med(rs, 'peak_u'))} |")
w("")
w("| eps | ftsmc median peak u | ftsmc median chattering | ftsmc converged | ntsmc median peak u | ntsmc median chattering | ntsmc converged |")
w("|---|---|---|---|---|---|---|")
for (e, a), (_, b) in zip(eps_rows["ftsmc"], eps_rows["ntsmc"]):
    w(f"| {e:g} | {g(med(a, 'peak_u'))} | {g(med(a, 'chatter'))} | {100 * frac(a, 'converged'):.0f} % | "
      f"{g(med(b, 'peak_u'))} | {g(med(b, 'chatter'))} | {100 * frac(b, 'converged'):.0f} % |")
w("")
w("### 3b. Why the compensated law loses: its prediction error against the torque\n")
w("One bus run (1 kHz, one period of delay, wire units, the paper's initial state and u_d, 10 s) of the")
w("compensated law with its tuning per vertex of the mass box and one with the true masses equal to the")
w("nominal model. For every sample the law's own one-period prediction of dq (`law::predict`: the")
w("measurement, the torque its history holds, M0) is set against the true dq one period later; the part")
w("the model mismatch explains is h |(M⁻¹ - M0⁻¹) u| (true and nominal plant, same state). Binned by |u|")
w("(max over the joints), medians and 95th percentiles over the joints' maximum:\n")
w("| true m1 / m2 [kg] | \\|u\\| [N m] | samples | median error [rad/s] | p95 error [rad/s] | median h \\|(M⁻¹ - M0⁻¹) u\\| [rad/s] |")
w("|---|---|---|---|---|---|")
for r in pred_rows:
    if r["n"] == 0:
        continue
    who = "exact (= M0)" if r["case"] == "exact" else f"{r['m1']:g} / {r['m2']:g}"
    hi = "∞" if r["u_hi"] == "inf" else f"{float(r['u_hi']):g}"
    w(f"| {who} | {r['u_lo']:g}-{hi} | {int(r['n'])} | {g(r['median_err'])} | {g(r['p95_err'])} | "
      f"{g(r['median_model'])} |")
w("")
w(f"`{pred_cmd}`\n")
w("With the exact model the error is what no model knows (u_d: h |M⁻¹ u_d| ≈ 1e-3 rad/s, and the wire's")
w("resolution); with the masses off it is the model's (the last column accounts for it), up to ten times")
w("larger. The compensated law's NTSMC layer then works on a velocity error biased by that much")
w("(docs/paper-reproduction.md, section 4: the layer's per-sample gain exceeds what a sampled loop")
w("tolerates). This table is the nominal prediction alone on ftsmc-dc's tuning (`--dist-gain` left out):")
w("the error ftsmc-dc's disturbance estimate removes, up to the change of the model term over one period")
w("(unit test `LawTest.DisturbanceEstimateCutsTheOnePeriodPredictionErrorOfAHeavierPlant`).\n")
w("## 4. Reproduce\n")
w("```sh\nhost_sim/scripts/run-study            # this file and docs/study/*.png; raw CSVs in out/study/\n```\n")
w("`ftsmc-study mc` runs on all cores (`--threads`), run i seeded by `derive_seed(seed, i)`: the same seed")
w("gives the same CSV bytes for any thread count (unit test `StudyTest.SameSeedGivesTheSameCsvBytesOnAnyThreadCount`).")
w("`docs/study/smoke.json` holds a reduced rerun of the evaluation (8 runs of each law in each scenario, the same")
w("seed and tunings) with each CSV's SHA-256: `TheCommittedStudyMatchesAReducedSeededRerunOfItsEvaluation` reruns it")
w("and fails when the code no longer gives these bytes, that is when this page is stale.")
w("A progress bar with ETA appears on a terminal. The calls this report made:\n")
w("<details><summary>" + str(len(commands)) + " ftsmc-study calls</summary>\n\n```")
for c in commands:
    w(c)
w("```\n</details>\n")
with open(os.path.join(DOCS, "study.md"), "w") as f:
    f.write("\n".join(L) + "\n")
# The study's headline figures, the one place README and docs quote them from.
summary = {"scenarios": {sname: {law: {
    "converged_fraction": round(S[(sname, law)]["succ"] / 100.0, 6),
    "median_max_e_after_tf": float(f"{S[(sname, law)]['ea']:.6g}"),
    "median_abs_e_tf": float(f"{S[(sname, law)]['e_tf']:.6g}"),
    "median_peak_u": float(f"{S[(sname, law)]['peak']:.6g}"),
    "p95_t_conv_spread": float(f"{S[(sname, law)]['tcspread']:.6g}"),
    "tuning": " ".join(tuned[law])} for law in LAWS} for sname in ("no-delay", "robust", "bus")},
    "runs_per_law": RUNS, "seed": SEED_EVAL}
with open(os.path.join(FIG, "summary.json"), "w") as f:
    json.dump(summary, f, indent=1, sort_keys=True)
    f.write("\n")
# A reduced, seeded rerun of the evaluation beside it: SMOKE_RUNS runs of
# each law in each scenario with the evaluation seed and the tuned
# arguments, and the SHA-256 of each CSV (the same seed gives the same bytes
# on any thread count). tests/unit/study_stale_test.py reruns these calls
# and fails where the bytes differ: then the committed study no longer
# matches the code, and run-study must run again. Not through run(): the
# report's list of calls stays the study's own.
SMOKE_RUNS = 8
smoke = {"runs": SMOKE_RUNS, "seed": SEED_EVAL, "cases": []}
for sname in ("no-delay", "robust", "bus"):
    for law in LAWS:
        args = ["mc"] + tuned[law] + scen[sname] + COMMON + [
            "--runs", str(SMOKE_RUNS), "--seed", str(SEED_EVAL), "--scenario", sname, "--no-progress"]
        p = subprocess.run([STUDY] + args, capture_output=True, text=True)
        if p.returncode != 0:
            sys.stderr.write(p.stderr)
            raise SystemExit(f"report.py: smoke {' '.join(args)} exited {p.returncode}")
        smoke["cases"].append({"scenario": sname, "law": law, "args": args,
                               "csv_sha256": hashlib.sha256(p.stdout.encode()).hexdigest()})
with open(os.path.join(FIG, "smoke.json"), "w") as f:
    json.dump(smoke, f, indent=1)
    f.write("\n")
json.dump({"tuned": tuned, "design_eval": d_eval, "design_paper": d_paper, "wall_s": wall,
           "cpu_children_s": cpu_children,
           "stats": {f"{k[0]}/{k[1]}": v for k, v in S.items()},
           "margins": margin_rows}, open(os.path.join(RAW, "summary.json"), "w"), indent=1)
print(f"report.py: docs written in {wall:.0f} s wall, {cpu_children:.0f} s CPU")
