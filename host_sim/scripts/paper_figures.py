#!/usr/bin/python3
"""The headline figures of a run-paper output folder, as JSON on stdout.

run-paper writes them to docs/paper/figures.json (the committed full run);
README.md and docs/paper-reproduction.md quote them, and the unit test
DocsQuoteThePaperAndStudyFiguresOfTheCommittedRuns re-runs each case's
command and checks both the figures and the quotes.

usage: paper_figures.py RUN_PAPER_OUT_DIR"""
import json
import os
import sys


def figures(summary, command):
    """The figures of one case from ftsmc-sim's summary JSON."""
    rate = summary["rate_hz"]
    fault = summary["fault"]
    return {
        "command": command,
        "v": summary["params"]["v"],
        "e_tf": summary["e_tf"],
        "max_abs_e_tf": max(abs(x) for x in summary["e_tf"]),
        "max_abs_e_after_tf": summary["max_abs_e_after_tf"],
        "max_abs_u": summary["max_abs_u"],
        "u_jump_at_tf": summary["u_jump_at_tf"],
        "max_du_elsewhere": summary["max_du_elsewhere"],
        "max_minv_d": summary["max_minv_d"],
        "fault": fault,
        # the sample index of the first fault over the rate: the time of the fault
        "fault_t_s": summary["first_fault_sample"] / rate if fault != "none" else None,
    }


# The cases README.md and docs/paper-reproduction.md quote.
CASES = ("printed_v5", "picked_v", "recommended")


def main():
    out = sys.argv[1]
    doc = {"generated_by": "host_sim/scripts/run-paper", "cases": {}}
    for name in CASES:
        d = os.path.join(out, name)
        with open(os.path.join(d, "summary.json")) as f:
            summary = json.load(f)
        with open(os.path.join(d, "command.txt")) as f:
            command = f.read().strip()
        doc["cases"][name] = figures(summary, command)
    json.dump(doc, sys.stdout, indent=1, sort_keys=True)
    print()


if __name__ == "__main__":
    main()
