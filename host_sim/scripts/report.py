#!/usr/bin/python3
"""Headline table of a run-paper output folder (markdown on stdout)."""
import json
import os
import sys

out = sys.argv[1]
print("| case | v | e(tf) [rad] | de(tf) [rad/s] | max abs e after tf [rad] | max abs u [N m] | "
      "u step at tf [N m] | max du/sample [N m] | max abs M0^-1 d | v > bound | fault | command |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for name in ("printed_v5", "picked_v", "recommended", "n3", "n4", "n5", "bus"):
    d = os.path.join(out, name)
    if not os.path.isdir(d):
        continue
    j = json.load(open(os.path.join(d, "summary.json")))
    cmd = open(os.path.join(d, "command.txt")).read().strip()
    e = ", ".join(f"{x:.2e}" for x in j["e_tf"])
    de = ", ".join(f"{x:.2e}" for x in j["de_tf"])
    md = ", ".join(f"{x:.2f}" for x in j["max_minv_d"])
    print(f"| {name} | {j['params']['v']:g} | {e} | {de} | {j['max_abs_e_after_tf']:.2e} | "
          f"{j['max_abs_u']:.1f} | {j['u_jump_at_tf']:.3f} | {j['max_du_elsewhere']:.2f} | {md} | "
          f"{'yes' if j['sliding_bound_ok'] else 'no'} | {j['fault']} | `{cmd}` |")
