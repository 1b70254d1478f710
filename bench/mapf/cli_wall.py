#!/usr/bin/env python3
"""Wall time of `interrap mapf`, process start to the result file, one and two threads side by side.

    bench/mapf/cli_wall.py build/release/cli/interrap /work/shared/data/mapf [repetitions [sizes]]

For every scenario even-1..5 and 100, 200, 400 agents (or `sizes`, say 400 or 100,200) it runs the CLI `repetitions` times (default 5)
with one and with two threads, alternating which goes first, and prints the medians of the wall time
the parent measures (fork to exit, the result file written before the exit) and the result files'
agreement (they must be byte-identical but for comp_time). The load average is printed before and
after, and how many cores the machine gives two CPU-bound processes at once (on a VM whose host is
busy the second vCPU may give little: a second thread needs a free core to help). With QUIET=1 in the environment
every pair waits (up to 20 s) until no other process is running (/proc/stat's procs_running, three
samples 0.2 s apart), so that the pairs are measured in the machine's quiet moments; the pairs that
found none are counted. With BEFORE=/path/to/an/older/interrap it runs that binary too, in the same
rotation, and prints its columns beside. With SCENARIOS=a.scen,b.scen it runs those scenario files of
the map instead of even-1..5 (bench/mapf/even_scenario.py makes more of their kind).
"""
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time


def run(cli, data, scen, agents, threads, out):
    """Wall time in ms of one run, fork to exit; `scen` is a scenario file's path."""
    args = [cli, "mapf", f"{data}/warehouse-10-20-10-2-1.map", scen, "--agents", str(agents),
            "--threads", str(threads), "--out", out]
    start = time.perf_counter()
    subprocess.run(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return (time.perf_counter() - start) * 1e3


def procs_running():
    with open("/proc/stat") as f:
        for line in f:
            if line.startswith("procs_running"):
                return int(line.split()[1])
    return 0


def wait_for_quiet():
    """True when three samples in a row saw this process alone running (within 20 s)."""
    deadline = time.time() + 20
    calm = 0
    while time.time() < deadline:
        calm = calm + 1 if procs_running() <= 1 else 0
        if calm >= 3:
            return True
        time.sleep(0.2)
    return False


def cores_given():
    """How many cores the machine gives two CPU-bound processes at once: one process's loop alone,
    then two of them side by side, as (one's time) / (the pair's time) * 2. 2.0 on two free cores; on
    a VM whose host is busy the second vCPU may add little (1.1 was seen), and then no second thread
    can make a run faster, whatever the program does."""
    loop = "x = 0\nfor i in range(6_000_000): x += i"
    def timed(n):
        start = time.perf_counter()
        procs = [subprocess.Popen([sys.executable, "-c", loop]) for _ in range(n)]
        for p in procs:
            p.wait()
        return time.perf_counter() - start
    one = min(timed(1) for _ in range(2))
    two = min(timed(2) for _ in range(2))
    return 2 * one / two


def result_body(path):
    with open(path) as f:
        return re.sub(r"comp_time=.*\n", "", f.read())


def main():
    cli, data = sys.argv[1], sys.argv[2]
    repetitions = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    sizes = [int(a) for a in sys.argv[4].split(",")] if len(sys.argv) > 4 else [100, 200, 400]
    print("load average before: %.2f %.2f %.2f" % os.getloadavg())
    print(f"cores given to two CPU-bound processes: {cores_given():.2f} (of {os.cpu_count()})")
    quiet = os.environ.get("QUIET") == "1"
    noisy = 0
    tmp = tempfile.mkdtemp()
    binaries = [("", cli)]
    if os.environ.get("BEFORE"):
        binaries.insert(0, ("before, ", os.environ["BEFORE"]))
    configs = [(label, binary, threads) for label, binary in binaries for threads in (1, 2)]
    heads = [f"{label}{'one thread' if t == 1 else 'two threads'}" for label, _, t in configs]
    print("| agents | scenario | " + " | ".join(heads) + " | two / one | same result |")
    print("| --- | --- | " + " | ".join("---" for _ in heads) + " | --- | --- |")
    scenarios = [(f"even-{k}", f"{data}/warehouse-10-20-10-2-1-even-{k}.scen") for k in range(1, 6)]
    if os.environ.get("SCENARIOS"):
        scenarios = [(os.path.basename(p), p) for p in os.environ["SCENARIOS"].split(",")]
    for agents in sizes:
        for name, scen in scenarios:
            times = [[] for _ in configs]
            for r in range(repetitions):
                if quiet and not wait_for_quiet():
                    noisy += 1
                # Alternate the order: the first of a rotation does not always meet the same machine.
                rotation = list(range(len(configs)))
                if r % 2 == 1:
                    rotation.reverse()
                for k in rotation:
                    label, binary, threads = configs[k]
                    times[k].append(run(binary, data, scen, agents, threads, f"{tmp}/r{k}.txt"))
            bodies = {result_body(f"{tmp}/r{k}.txt") for k in range(len(configs))}
            medians = [statistics.median(t) for t in times]
            one, two = medians[-2], medians[-1]
            cells = " | ".join(f"{m:.0f} ms" for m in medians)
            print(f"| {agents} | {name} | {cells} | {two / one:.2f} | "
                  f"{'yes' if len(bodies) == 1 else 'NO'} |", flush=True)
    print("load average after: %.2f %.2f %.2f" % os.getloadavg())
    if quiet:
        print(f"pairs that found no quiet moment: {noisy}")
    print(f"cores given to two CPU-bound processes, after: {cores_given():.2f}")


if __name__ == "__main__":
    main()
