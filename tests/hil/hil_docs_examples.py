#!/usr/bin/python3
"""Docs examples run as printed.

Extracts the rig examples from README.md and docs/*.md and runs them
here (inside the VM: the vcan exists): every ```sh block that starts
ftsmc-drive-sim, minus the set-up lines (sudo/cmake) and the interactive
`candump`, and the command inside `host_sim/scripts/vcan-run -- bash -c '...'`.
Each must exit 0 with no drive EMCY (other than 0x0000 error reset) and no
controller fault, unless the block says what it demonstrates with a line
`# expect: exit N, fault NAME` (the fault-injection example): then it must
end exactly so (a documented example whose law leaves the drives' position
limit ends in EMCY 0x8611 and fails here). A block with a line
`# expect: last NAME = VALUE` (the client walk-through of docs/client.md)
must also have printed, as the last of its ftsmc-client JSON lines that
name NAME, the value VALUE: the final `get` after the restart shows the
stored value, not the one the `set` before it printed.
Each example runs in a fresh scratch directory with build/default (the
tree under test) and host_sim (the client) linked into it, so that what
it writes (a --store file) is not left from an earlier run.
usage: hil_docs_examples.py BIN_DIR OUT_DIR"""
import glob
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hil_common as h

# FTSMC_DOCS_ROOT: read the docs from another checkout (to show that an old
# text fails); default: this source tree.
ROOT = os.environ.get("FTSMC_DOCS_ROOT") or os.path.abspath(
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


# Wall time one example may take: the client walk-through of docs/client.md
# (two controller boots, three moves in lockstep at 250 SYNCs/s and a
# dozen ftsmc-client starts, each seconds of Python start-up in the VM) is
# the longest: on a host at load average 11 it had reached the restart
# after 397 s (a client start took about 40 s there).
kExampleTimeoutS = 800


def sh_blocks(text):
    return re.findall(r"```sh\n(.*?)```", text, re.S)


def expectation(block):
    """(exit status, fault name) a block declares with `# expect: exit N, fault NAME`, or (0, None)."""
    m = re.search(r"#\s*expect:\s*exit\s+(\d+),\s*fault\s+([a-z_]+)", block)
    return (int(m.group(1)), m.group(2)) if m else (0, None)


def last_value(block):
    """(NAME, VALUE) a block declares with `# expect: last NAME = VALUE`, or None."""
    m = re.search(r"#\s*expect:\s*last\s+(\S+)\s*=\s*(\S+)", block)
    return (m.group(1), float(m.group(2))) if m else None


def printed_values(stdout, name):
    """The values of the ftsmc-client JSON lines {"name": NAME, "value": v}, in order."""
    out = []
    for ln in stdout.splitlines():
        if not ln.startswith("{"):
            continue
        try:
            doc = json.loads(ln)
        except ValueError:
            continue
        if isinstance(doc, dict) and doc.get("name") == name:
            out.append(doc.get("value"))
    return out


def examples(path):
    text = open(path).read()
    out = []
    for block in sh_blocks(text):
        if "ftsmc-drive-sim" not in block:
            continue
        expect = (*expectation(block), last_value(block))
        m = re.search(r"vcan-run -- bash -c '(.*?)'", block, re.S)
        if m:
            out.append(("vcan-run", m.group(1), expect))
            continue
        lines = []
        for ln in block.replace("\\\n", " ").splitlines():
            cmd = ln.split(" #")[0].strip()
            if not cmd or cmd.startswith(("sudo ", "cmake ", "candump ")):
                continue
            lines.append(cmd)
        out.append(("workstation", "\n".join(lines), expect))
    return out


def main():
    bin_dir, out, ifname, _, _ = h.setup()
    build = os.path.dirname(os.path.abspath(bin_dir))  # .../build/default
    found = []
    docs = ["README.md"] + sorted(os.path.relpath(p, ROOT) for p in glob.glob(os.path.join(ROOT, "docs", "*.md")))
    for doc in docs:
        for kind, script, expect in examples(os.path.join(ROOT, doc)):
            found.append((doc, kind, script, expect))
    h.check(len(found) >= 3, f"expected the rig examples of the README and docs/ (docs/hil.md: 3 and more), found {len(found)}")
    h.check(any(e[1] for _, _, _, e in found),
            "expected the docs/hil.md fault-injection example (`# expect: exit N, fault NAME`)")
    for n, (doc, kind, script, (want_rc, want_fault, want_last)) in enumerate(found):
        # A scratch directory where build/default is the tree under test, so
        # that the example's relative paths and output files work as printed.
        work = os.path.join(out, f"docs-example-{n}")
        shutil.rmtree(work, ignore_errors=True)
        os.makedirs(os.path.join(work, "build"))
        os.symlink(build, os.path.join(work, "build", "default"))
        os.symlink(os.path.join(ROOT, "host_sim"), os.path.join(work, "host_sim"))
        print(f"--- {doc} ({kind}):\n{script}")
        # set -e: a failing command is the example's exit status; the trap
        # takes the background drive sim down whatever happens.
        full = "set -e\ntrap 'kill $(jobs -p) 2>/dev/null || true' EXIT\n" + script + "\n"
        env = dict(os.environ, FTSMC_CAN_IFACE=ifname)
        # Its own session: on a timeout the whole group goes (the trap does
        # not run on SIGKILL, and a left-over rig would disturb the next).
        t0 = time.monotonic()
        p = subprocess.Popen(["bash", "-c", full], cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env=env, start_new_session=True)
        try:
            stdout, stderr = p.communicate(timeout=kExampleTimeoutS)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            stdout, stderr = p.communicate()
        r = subprocess.CompletedProcess(p.args, p.returncode, stdout, stderr)
        log = r.stdout + r.stderr
        with open(os.path.join(out, f"docs-example-{n}.log"), "w") as f:
            f.write(log)
        took = time.monotonic() - t0
        print(f"{doc} ({kind}): {took:.0f} s")
        h.check(took < kExampleTimeoutS, f"{doc} example did not end in {kExampleTimeoutS} s:\n{log[-3000:]}")
        if want_fault is not None:
            # A demonstration of a fault: it must end in exactly that one.
            h.check(r.returncode == want_rc, f"{doc} example exits {r.returncode}, expected {want_rc}:\n{log[-3000:]}")
            h.check(f"ftsmc-controller: fault " in log and f"({want_fault})" in log,
                    f"{doc} example: expected controller fault {want_fault}:\n{log[-3000:]}")
            print(f"{doc} ({kind}): exit {want_rc}, fault {want_fault}, as the example says")
            continue
        emcy = [m for m in re.findall(r"EMCY 0x([0-9A-F]{4})", log) if m != "0000"]
        h.check(r.returncode == 0, f"{doc} example exits {r.returncode}:\n{log[-3000:]}")
        h.check(not emcy, f"{doc} example: drive EMCY {emcy}:\n{log[-3000:]}")
        h.check("ftsmc-controller: fault" not in log, f"{doc} example: controller fault:\n{log[-3000:]}")
        if want_last is not None:
            name, value = want_last
            got = printed_values(r.stdout, name)
            h.check(got and got[-1] == value,
                    f"{doc} example: the last {name} printed is {got[-1] if got else None}, expected {value} "
                    f"(all: {got}):\n{log[-3000:]}")
            print(f"{doc} ({kind}): the last {name} printed is {value}")
        print(f"{doc} ({kind}): exit 0, no EMCY, no fault")


h.run_main(main)
