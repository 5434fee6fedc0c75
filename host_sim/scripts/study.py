#!/usr/bin/python3
"""Parameter studies with ftsmc-sim; prints markdown tables.

Usage: study.py SIM [OUT.md]
  gain     v scan at the paper's other parameters (1 kHz, no delay)
  rate     sample rate, delay and quantization vs. boundary layer choices
Each row is one ftsmc-sim run; the command line is in the row's last column,
so any number can be reproduced alone.
"""
import json
import os
import subprocess
import sys


def run(sim, args):
    p = subprocess.run([sim, *args, "--summary-json", "-"], capture_output=True, text=True)
    if p.returncode not in (0, 1):
        raise SystemExit(f"{sim} {' '.join(args)}: exit {p.returncode}: {p.stderr}")
    return json.loads(p.stdout)


def bus_tuning(sim):
    """ftsmc-controller's default law (law::kBusTuning) as flags, from the
    controller built beside SIM (build/<preset>/host_sim/{sim,controller}/)."""
    ctrl = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(sim))), "controller", "ftsmc-controller")
    p = subprocess.run([ctrl, "--print-defaults"], capture_output=True, text=True, check=True)
    return json.loads(p.stdout)["bus_tuning_flags"]


def fmt(x):
    return f"{x:.2e}"


def row(sim, label, args):
    j = run(sim, args)
    e_tf = max(abs(v) for v in j["e_tf"])
    return (f"| {label} | {fmt(e_tf)} | {fmt(j['max_abs_e_after_tf'])} | {j['max_abs_u']:.1f} | "
            f"{j['u_jump_at_tf']:.3f} | {j['max_du_elsewhere']:.2f} | "
            f"{j['max_minv_d'][0]:.2f}, {j['max_minv_d'][1]:.2f} | "
            f"{'yes' if j['sliding_bound_ok'] else 'no'} | {j['fault']} | "
            f"`ftsmc-sim {' '.join(args)}` |")


HEAD = ("| case | max abs e(tf) [rad] | max abs e after tf [rad] | max abs u [N m] | u step at tf [N m] | "
        "max du/sample [N m] | max abs M0^-1 d [rad/s^2] | v > bound | fault | command |\n"
        "|---|---|---|---|---|---|---|---|---|---|")


def main():
    sim = sys.argv[1]
    out = []
    out.append("### Gain v (paper's parameters otherwise; 1 kHz, no delay, ideal sensors)\n")
    out.append(HEAD)
    for v in ("5", "8", "10", "15", "19.5", "25", "30"):
        out.append(row(sim, f"v = {v}", ["--v", v]))
    out.append("\n### Sampling, delay and quantization (v = 19.5, n = 3)\n")
    out.append(HEAD)
    rec = ["--v", "19.5", "--ntsmc-layer", "bumpless"]
    cases = [
        ("50 kHz, paper layer (near continuous time)", ["--v", "19.5", "--rate-hz", "50000"]),
        ("50 kHz, bumpless NTSMC layer", [*rec, "--rate-hz", "50000"]),
        ("1 kHz, paper layer", ["--v", "19.5"]),
        ("1 kHz, bumpless", rec),
        ("1 kHz, bumpless + layer-dt 1 ms (recommended)", [*rec, "--layer-dt", "0.001"]),
        ("1 kHz, recommended, 16-bit encoder", [*rec, "--layer-dt", "0.001", "--encoder-cpr", "65536"]),
        ("1 kHz, recommended, 1 sample delay", [*rec, "--layer-dt", "0.001", "--delay-samples", "1"]),
        ("1 kHz, recommended, 1 sample delay + wire units", [*rec, "--layer-dt", "0.001", "--delay-samples", "1", "--wire"]),
        ("1 kHz, bus tuning: eps 0.01, layer-dt 4 ms, delay 1, wire", [*bus_tuning(sim), "--delay-samples", "1", "--wire"]),
        ("500 Hz, bus tuning, delay 1, wire", [*rec, "--eps", "0.01", "--layer-dt", "0.008", "--rate-hz", "500", "--delay-samples", "1", "--wire"]),
        ("1 kHz, recommended, 2 samples delay", [*rec, "--layer-dt", "0.001", "--delay-samples", "2"]),
    ]
    for label, args in cases:
        out.append(row(sim, label, args))
    out.append("\n### Convergence exponent n (recommended 1 kHz configuration)\n")
    out.append(HEAD)
    for n in ("3", "4", "5"):
        out.append(row(sim, f"n = {n}", [*rec, "--layer-dt", "0.001", "--n", n]))
    text = "\n".join(out) + "\n"
    if len(sys.argv) > 2:
        with open(sys.argv[2], "w") as f:
            f.write(text)
    print(text)


if __name__ == "__main__":
    main()
