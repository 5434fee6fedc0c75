#!/usr/bin/python3
"""Figures in the manner of the paper's Fig. 1-7 from ftsmc-sim CSV files.

Usage:
  plot.py single RUN.csv OUTDIR [--title T] [--prefix P] [--eps E]
      Fig. 1-4: angles, velocities, torques, sliding variables.
  plot.py compare-n OUTDIR N3.csv N4.csv N5.csv [--prefix P]
      Fig. 5-7: angle errors, velocity errors and torques for n = 3, 4, 5.
  plot.py front RUN.csv OUT.png [--tf TF]
      The README's figure: |q - q_d| of both joints on a log scale, tf marked.

Runs with Debian's python3-matplotlib (/usr/bin/python3), no other packages.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    cols = {k: [float(r[k]) for r in rows] for k in rows[0].keys()}
    return cols


def arg(argv, name, default=None):
    if name in argv:
        i = argv.index(name)
        return argv[i + 1]
    return default


def save(fig, outdir, name):
    path = os.path.join(outdir, name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(path)


def single(argv):
    src, outdir = argv[0], argv[1]
    title = arg(argv, "--title", os.path.basename(src))
    prefix = arg(argv, "--prefix", "")
    eps = arg(argv, "--eps")
    d = load(src)
    t = d["t"]
    os.makedirs(outdir, exist_ok=True)

    def pair(ylabel, a, b, fname, fig_title, refs=None):
        fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
        for i, (ax, key) in enumerate(zip(axes, (a, b))):
            ax.plot(t, d[key], label=key, lw=1.2)
            if refs:
                ax.plot(t, d[refs[i]], "--", label=refs[i], lw=1.0)
            ax.axvline(5.0, color="grey", lw=0.6, ls=":")
            ax.set_ylabel(ylabel.format(i + 1))
            ax.grid(alpha=0.3)
            ax.legend(loc="best", fontsize=8)
        axes[-1].set_xlabel("t [s]")
        axes[0].set_title(f"{fig_title} - {title}", fontsize=10)
        save(fig, outdir, prefix + fname)

    pair("joint {} [rad]", "q1", "q2", "fig1_angles.png", "Fig. 1 angles", refs=("qd1", "qd2"))
    pair("joint {} [rad/s]", "dq1", "dq2", "fig2_velocities.png", "Fig. 2 velocities",
         refs=("dqd1", "dqd2"))
    pair("u{} [N m]", "u1", "u2", "fig3_torques.png", "Fig. 3 torques")
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for i, (ax, key) in enumerate(zip(axes, ("s1", "s2"))):
        ax.plot(t, d[key], lw=1.0, label=key + " (S1 up to tf, S2 after)")
        if eps:
            e = float(eps)
            ax.axhline(e, color="r", lw=0.6, ls="--", label="+/- eps")
            ax.axhline(-e, color="r", lw=0.6, ls="--")
            ax.set_ylim(-20 * e, 20 * e)
        ax.axvline(5.0, color="grey", lw=0.6, ls=":")
        ax.set_ylabel(f"S joint {i + 1}")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"Fig. 4 sliding variables - {title}", fontsize=10)
    save(fig, outdir, prefix + "fig4_sliding.png")


def compare_n(argv):
    outdir, files = argv[0], argv[1:4]
    prefix = arg(argv, "--prefix", "")
    runs = [(n, load(f)) for n, f in zip((3, 4, 5), files)]
    os.makedirs(outdir, exist_ok=True)

    def fig_of(name, fname, series, ylabel):
        fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
        for j, ax in enumerate(axes):
            for n, d in runs:
                ax.plot(d["t"], series(d, j), lw=1.1, label=f"n = {n}")
            ax.axvline(5.0, color="grey", lw=0.6, ls=":")
            ax.set_ylabel(ylabel.format(j + 1))
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        axes[-1].set_xlabel("t [s]")
        axes[0].set_title(name, fontsize=10)
        save(fig, outdir, prefix + fname)

    fig_of("Fig. 5 angle errors, n = 3, 4, 5", "fig5_errors_n.png",
           lambda d, j: [a - b for a, b in zip(d[f"q{j + 1}"], d[f"qd{j + 1}"])], "e{} [rad]")
    fig_of("Fig. 6 velocity errors, n = 3, 4, 5", "fig6_velocity_errors_n.png",
           lambda d, j: [a - b for a, b in zip(d[f"dq{j + 1}"], d[f"dqd{j + 1}"])], "de{} [rad/s]")
    fig_of("Fig. 7 torques, n = 3, 4, 5", "fig7_torques_n.png",
           lambda d, j: d[f"u{j + 1}"], "u{} [N m]")


def front(argv):
    src, path = argv[0], argv[1]
    tf = float(arg(argv, "--tf", "5"))
    d = load(src)
    fig, ax = plt.subplots(figsize=(7, 3.2))
    for j in (1, 2):
        # The floor keeps an exact zero (possible in float) on the log axis.
        e = [max(abs(a - b), 1e-12) for a, b in zip(d[f"q{j}"], d[f"qd{j}"])]
        ax.semilogy(d["t"], e, lw=1.1, label=f"joint {j}")
    ax.axvline(tf, color="grey", lw=0.8, ls=":")
    ax.text(tf, 1.0, " tf", va="top", fontsize=9, transform=ax.get_xaxis_transform())
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|q - q_d| [rad]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title("Tracking error: finite-time convergence at tf", fontsize=10)
    fig.tight_layout()
    # No software version in the file: the same run gives the same bytes.
    fig.savefig(path, dpi=100, metadata={"Software": None})
    plt.close(fig)
    print(path)


if __name__ == "__main__":
    commands = {"single": single, "compare-n": compare_n, "front": front}
    if len(sys.argv) < 2 or sys.argv[1] not in commands:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    commands[sys.argv[1]](sys.argv[2:])
