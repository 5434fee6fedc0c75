#!/usr/bin/python3
"""The SocketCAN backend (hal/socketcan) on a real CAN controller driver
(label sja1000; run under host_sim/scripts/vcan-run --sja1000, where can0
and can1 are two emulated SJA1000 on one bus, driven by the kernel's
sja1000 driver). vcan exercises neither of the two paths tested here:

1. The TX queue fills (ENOBUFS). The driver holds one frame in the chip and
   stops the queue until the TX-complete interrupt; the qdisc keeps 10
   frames and refuses the next with ENOBUFS. QEMU's model completes a
   transmission within the register write, so the queue fills only when
   the interrupt is served on the other vCPU than the sender's (measured:
   on the IRQ's own vCPU no burst ever failed; on the other one 163 of 200
   sendmmsg bursts of 16 did; on a quiet host not always). To make it
   certain the interrupt is delayed as a busy CPU delays it: vcan-run
   --sja1000 boots with threadirqs (handlers in threads at SCHED_FIFO 50)
   and puts can0's on CPU 0; the probe runs on CPU 1 with a SCHED_FIFO 99
   hog on CPU 0 for 300 ms. Checked: the kernel pushed back
   (would_block > 0: else the test proved nothing) and every frame still
   left the chip exactly once, in order (the driver's echo on can0 and its
   tx_packets counter), with no hard error
   (so ENOBUFS is a retry, not an error, and a retry neither drops nor
   duplicates nor reorders), for the batched (sendmmsg) and unbatched
   (write) paths.
   (The far side, can1, can lose some of them: its chip's 64-byte receive
   FIFO overruns when its interrupt is late; reported, not checked here.)
2. Received frames are lost, never silently. (a) The receiver reads only
   after 64 bursts of 64, so its socket's queue overflows: SO_RXQ_OVFL.
   (b) It reads after every burst while the chip's interrupt waits behind
   the hog (below), so the chip's 5-frame FIFO overruns: the driver's data-
   overrun error frame (CAN_ERR_CRTL_RX_OVERFLOW). Checked each time: frames were lost (else nothing was
   tested) and SocketCanPort::rx_lost() is not 0; for (b), that the loss was
   the controller's and was counted from its error frames. The control
   task latches frames_lost on that count (ControlTaskFramesLost.*).

Also checked: the interfaces are what the rig claims (sja1000 driver,
1 Mbit/s, ERROR-ACTIVE, a 10-frame TX queue).
"""
import json
import os
import re
import subprocess
import sys

import hil_common as h


def irq_cpu(ifname):
    """The CPU that serves ifname's interrupt: vcan-run --sja1000 puts can0's
    on CPU 0 and can1's on CPU 1 and says so in FTSMC_CAN_IRQ_CPUS; checked
    against /proc/irq/N/smp_affinity_list."""
    cpus = os.environ.get("FTSMC_CAN_IRQ_CPUS", "").split()
    h.check(len(cpus) == 2, f"FTSMC_CAN_IRQ_CPUS={cpus}: not set by vcan-run --sja1000")
    cpu = int(cpus[["can0", "can1"].index(ifname)])
    with open("/proc/interrupts") as f:
        irq = next((l.split(":")[0].strip() for l in f if l.split() and l.split()[-1] == ifname), None)
    h.check(irq is not None, f"no interrupt line of its own for {ifname} in /proc/interrupts")
    with open(f"/proc/irq/{irq}/smp_affinity_list") as f:
        h.check(f.read().strip() == str(cpu), f"{ifname}'s IRQ {irq} is not on CPU {cpu}")
    return cpu


def probe(bin_dir, *args, cpu=None):
    argv = [f"{bin_dir}/../tests/hil/ftsmc-socketcan-probe", *args]
    if cpu is not None:
        argv = ["taskset", "-c", str(cpu)] + argv
    p = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    print(" ".join(args), "->", p.stdout.strip(), p.stderr.strip())
    h.check(p.stdout.strip().startswith("{"), f"probe printed no result (exit {p.returncode})")
    return p.returncode, json.loads(p.stdout)


def main():
    bin_dir, out, ifname, _, _ = h.setup()
    peer = h.peer_iface()
    if h.bus() != "sja1000":
        print("needs the SJA1000 pair: run under host_sim/scripts/vcan-run --sja1000", file=sys.stderr)
        sys.exit(77)
    for i in (ifname, peer):
        link = subprocess.run(["ip", "-details", "link", "show", i], capture_output=True, text=True).stdout
        print(link)
        h.check("can state ERROR-ACTIVE" in link, f"{i}: not an error-active CAN controller")
        h.check(re.search(r"bitrate 1000000\b", link), f"{i}: not at 1 Mbit/s")
        h.check("sja1000:" in link, f"{i}: not driven by the sja1000 driver")
        h.check(re.search(r"qlen 10\b", link), f"{i}: TX queue is not 10 frames")

    # 1. TX queue full -> ENOBUFS -> retried.
    h.check(os.cpu_count() >= 2, "needs 2 vCPUs (the TX interrupt on the other one)")
    other = 1 - irq_cpu(ifname)
    for mode in ([], ["--unbatched"]):
        rc, r = probe(bin_dir, "tx", "--tx", ifname, "--rx", peer, "--frames", "3000", *mode,
                      "--hog-cpu", str(1 - other), cpu=other)
        h.check(rc == 0 and r["ok"], f"TX {mode or 'batched'}: {r}")
        h.check(r["would_block"] > 0,
                f"TX {mode or 'batched'}: the kernel never pushed back (no ENOBUFS): nothing was tested")
        h.check(r["hard_errors"] == 0, "ENOBUFS was taken for a hard error")

    # 2a. Socket queue overflow is never silent.
    rc, r = probe(bin_dir, "rx", "--tx", peer, "--rx", ifname, "--frames", "20000", "--drain-every", "64")
    h.check(r["lost"] > 0, f"no frame was lost: nothing was tested ({r})")
    h.check(rc == 0 and r["ok"], f"frames lost silently: {r}")
    h.check(r["socket_drops"] > 0, "the socket's drops were not counted (SO_RXQ_OVFL)")
    a = r
    # 2b. The chip's FIFO overrun is never silent.
    rc, r = probe(bin_dir, "rx", "--tx", peer, "--rx", ifname, "--frames", "20000",
                  "--hog-cpu", str(irq_cpu(ifname)), cpu=other)
    h.check(rc == 0 and r["ok"], f"frames lost silently: {r}")
    h.check(r["controller_overflows"] > 0 and r["lost"] > 0,
            f"no FIFO overrun: the error-frame path was not exercised ({r})")
    h.check(r["error_frames"] >= r["controller_overflows"], "overflows counted without error frames")
    print(f"SJA1000: TX queue pushed back and every frame left once, in order; socket overflow: "
          f"{a['lost']} of {a['frames']} lost, rx_lost {a['rx_lost']}; FIFO overrun: {r['lost']} lost, "
          f"{r['controller_overflows']} overrun error frames counted")


h.run_main(main)
