#!/usr/bin/env python3
"""Wall time of `interrap mapf`, process start to the result file, one and two threads side by side.

    bench/mapf/cli_wall.py build/release/cli/interrap /work/shared/data/mapf [repetitions]

For every scenario even-1..5 and 100, 200, 400 agents it runs the CLI `repetitions` times (default 5)
with one and with two threads, alternating which goes first, and prints the medians of the wall time
the parent measures (fork to exit, the result file written before the exit) and the result files'
agreement (they must be byte-identical but for comp_time). The load average is printed before and
after: on a shared machine a second thread needs a free core to help.
"""
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time


def run(cli, data, scen, agents, threads, out):
    args = [cli, "mapf", f"{data}/warehouse-10-20-10-2-1.map",
            f"{data}/warehouse-10-20-10-2-1-even-{scen}.scen", "--agents", str(agents),
            "--threads", str(threads), "--out", out]
    start = time.perf_counter()
    subprocess.run(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return (time.perf_counter() - start) * 1e3


def result_body(path):
    with open(path) as f:
        return re.sub(r"comp_time=.*\n", "", f.read())


def main():
    cli, data = sys.argv[1], sys.argv[2]
    repetitions = int(sys.argv[3]) if len(sys.argv) > 3 else 5
    print("load average before: %.2f %.2f %.2f" % os.getloadavg())
    tmp = tempfile.mkdtemp()
    print("| agents | scenario | one thread | two threads | two / one | same result |")
    print("| --- | --- | --- | --- | --- | --- |")
    for agents in (100, 200, 400):
        for scen in range(1, 6):
            times = {1: [], 2: []}
            for r in range(repetitions):
                for threads in ((1, 2) if r % 2 == 0 else (2, 1)):
                    times[threads].append(run(cli, data, scen, agents, threads, f"{tmp}/t{threads}.txt"))
            same = result_body(f"{tmp}/t1.txt") == result_body(f"{tmp}/t2.txt")
            one = statistics.median(times[1])
            two = statistics.median(times[2])
            print(f"| {agents} | even-{scen} | {one:.0f} ms | {two:.0f} ms | {two / one:.2f} | "
                  f"{'yes' if same else 'NO'} |", flush=True)
    print("load average after: %.2f %.2f %.2f" % os.getloadavg())


if __name__ == "__main__":
    main()
