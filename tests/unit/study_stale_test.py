#!/usr/bin/env python3
"""The committed study (docs/study.md, docs/study/summary.json) still
matches the code: host_sim/study/report.py writes docs/study/smoke.json
beside them, a reduced, seeded rerun of the evaluation (a few runs of each
law in each scenario, the evaluation seed, the tuned arguments) with the
SHA-256 of each CSV. This reruns every call and compares the bytes: the
same seed gives the same CSV on any thread count, so any difference means
the law, the plant or the study changed since the study ran, and the
committed figures are stale (rerun host_sim/scripts/run-study).

It also checks that smoke.json belongs to the committed full run: one case
for each scenario and law of summary.json, with that law's tuning and the
full run's seed.

Usage: study_stale_test.py FTSMC_STUDY PROJECT_ROOT"""
import hashlib
import json
import os
import subprocess
import sys

study, root = sys.argv[1], sys.argv[2]
smoke = json.load(open(os.path.join(root, "docs/study/smoke.json")))
summary = json.load(open(os.path.join(root, "docs/study/summary.json")))
failures = []

if smoke["seed"] != summary["seed"]:
    failures.append(f"smoke.json seed {smoke['seed']}, summary.json's {summary['seed']}")
want = {(s, law) for s, laws in summary["scenarios"].items() for law in laws}
have = {(c["scenario"], c["law"]) for c in smoke["cases"]}
if want != have:
    failures.append(f"smoke.json cases {sorted(have)} are not summary.json's {sorted(want)}")

for c in smoke["cases"]:
    name = f"{c['scenario']}/{c['law']}"
    tuning = summary["scenarios"].get(c["scenario"], {}).get(c["law"], {}).get("tuning", "")
    args = c["args"]
    if " ".join(args[1:1 + len(tuning.split())]) != tuning:
        failures.append(f"{name}: smoke arguments {' '.join(args)} do not start with the study's tuning '{tuning}'")
    runs = args[args.index("--runs") + 1] if "--runs" in args else None
    if runs != str(smoke["runs"]) or args[args.index("--seed") + 1] != str(smoke["seed"]):
        failures.append(f"{name}: --runs/--seed of the call differ from smoke.json's {smoke['runs']}/{smoke['seed']}")
    p = subprocess.run([study] + args, capture_output=True, text=True)
    if p.returncode != 0:
        failures.append(f"{name}: ftsmc-study exited {p.returncode}: {p.stderr.strip()}")
        continue
    got = hashlib.sha256(p.stdout.encode()).hexdigest()
    if got != c["csv_sha256"]:
        failures.append(f"{name}: the reduced rerun's CSV differs from the committed study's "
                        f"({got[:12]} vs {c['csv_sha256'][:12]}): docs/study is stale, rerun host_sim/scripts/run-study")
    else:
        print(f"ok: {name}: {smoke['runs']} runs, CSV bytes as committed")

for f in failures:
    print("FAIL:", f, file=sys.stderr)
sys.exit(1 if failures else 0)
