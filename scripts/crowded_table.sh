#!/usr/bin/env bash
# The README's table of agent types on crowded.yaml: every agent type in both worlds over seeds 1 to N
# (default 20), means per run. Needs a built interrap (bash scripts/quickstart.sh run) and python3.
#
#   bash scripts/crowded_table.sh [SEEDS] [EXTRA interrap run FLAGS...]
#
# Prints one markdown row per world and agent type: orders done (min - max), orders no fleet could do,
# collisions, deadlocks found and left unresolved, messages per order.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
interrap=${INTERRAP:-$here/build/release/cli/interrap}
seeds=${1:-20}
[ $# -gt 0 ] && shift
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for world in grid khepera; do
  for agents in reactive local cooperative; do
    for seed in $(seq 1 "$seeds"); do
      "$interrap" run "$here/domains/forks/scenarios/crowded.yaml" --world "$world" --agents "$agents" \
        --seed "$seed" --summary-json "$out/$world-$agents-$seed.json" "$@" >/dev/null || true
    done
  done
done
python3 - "$out" "$seeds" <<'PY'
import json, sys, statistics as st
out, seeds = sys.argv[1], int(sys.argv[2])
print("| world | agents | orders done (min – max) | impossible | collisions | deadlocks | unresolved | messages per order |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for world in ("grid", "khepera"):
    for agents in ("reactive", "local", "cooperative"):
        runs = [json.load(open(f"{out}/{world}-{agents}-{s}.json")) for s in range(1, seeds + 1)]
        done = [r["orders_done"] for r in runs]
        c = {}
        for r in runs:
            for k, v in r.get("counters", {}).items():
                c.setdefault(k, []).append(v)
        def mean(key):
            v = c.get(key)
            return f"{st.mean(v):.1f}" if v else "–"
        msgs = st.mean(r["messages"] / max(1, r["orders_total"]) for r in runs)
        print(f"| {world} | {agents} | {st.mean(done):.2f} ({min(done)} – {max(done)}) | "
              f"{st.mean(r.get('orders_impossible', 0) for r in runs):.1f} | "
              f"{st.mean(r['collisions'] for r in runs):.1f} | {mean('deadlocks')} | "
              f"{st.mean(r.get('deadlocks_unresolved', 0) for r in runs):.1f} | {msgs:.0f} |")
PY
