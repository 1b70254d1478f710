#!/usr/bin/env python3
"""A scenario of movingai's "even" kind for any movingai map, from a seed: the check that the fleet's
figures hold beyond the five scenario files of ../shared (issue 19: other scenarios of the map are
judged too).

    bench/mapf/even_scenario.py MAP SEED OUT.scen

Like movingai's even scenarios: rows of `bucket map width height sx sy gx gy length`, 10 start/goal
pairs per bucket of the optimal 8-connected path length (no corner cutting; bucket = floor(length /
4)), the rows shuffled, every start distinct and every goal distinct, no `version` line.
"""
import heapq, math, random, sys
mp, seed, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
lines = open(mp).read().split('\n')
h = int(lines[1].split()[1]); w = int(lines[2].split()[1]); grid = lines[4:4 + h]
free = lambda x, y: 0 <= x < w and 0 <= y < h and grid[y][x] in '.G'
cells = [(x, y) for y in range(h) for x in range(w) if free(x, y)]
def dij(s):
    d = {s: 0.0}; q = [(0.0, s)]
    while q:
        c, (x, y) = heapq.heappop(q)
        if c > d[(x, y)]: continue
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                if dx == dy == 0: continue
                nx, ny = x + dx, y + dy
                if not free(nx, ny): continue
                if dx and dy and not (free(x + dx, y) and free(x, y + dy)): continue
                nc = c + (math.sqrt(2) if dx and dy else 1.0)
                if nc < d.get((nx, ny), 1e18): d[(nx, ny)] = nc; heapq.heappush(q, (nc, (nx, ny)))
    return d
rng = random.Random(seed)
buckets = {}; used_s = set(); used_g = set(); tries = 0
while tries < 4000:
    tries += 1
    s = rng.choice(cells)
    if s in used_s: continue
    d = dij(s)
    for _ in range(20):
        g = rng.choice(cells)
        if g in used_g or g == s or g not in d: continue
        b = int(d[g] // 4)
        if len(buckets.setdefault(b, [])) >= 10: continue
        buckets[b].append((s, g, d[g])); used_s.add(s); used_g.add(g)
        break
rows = [(b, r) for b, rs in buckets.items() for r in rs]
rng.shuffle(rows)
with open(out, 'w') as f:
    for b, (s, g, L) in rows:
        f.write(f"{b}\t{mp.split('/')[-1]}\t{w}\t{h}\t{s[0]}\t{s[1]}\t{g[0]}\t{g[1]}\t{L:.8f}\n")
print(out, len(rows))
