#!/usr/bin/env python3
"""gen.py {jittered|poisson} N {periodic|bounded|ball} SEED [BOX] OUT.json

Point sets made without desliver's generators (Python's own random), so
that the engine is also judged on inputs it was not tuned on:
- jittered: the g^3 grid (g = round(N^(1/3))) with every coordinate moved
  uniformly within +-0.3 cell, as the issue's benchmark family;
- poisson: dart throwing with minimum distance (0.5 / N)^(1/3) (periodic
  distances wrap), until N points or 100000 misses in a row.
BOX (periodic only) is lx,ly,lz; the points are scaled into it.
ball: the bounded set's points inside the ball inscribed in the unit cube
(about 52% of N), a curved hull that no box face straightens.
Coordinates are written with %.17g, so they reach desliver exactly."""
import math
import random
import sys


def jittered(n, rng):
    g = max(1, round(n ** (1 / 3)))
    return [[(i + 0.5 + rng.uniform(-0.3, 0.3)) / g,
             (j + 0.5 + rng.uniform(-0.3, 0.3)) / g,
             (k + 0.5 + rng.uniform(-0.3, 0.3)) / g]
            for i in range(g) for j in range(g) for k in range(g)]


def poisson(n, periodic, rng):
    r = (0.5 / n) ** (1 / 3)
    m = int(math.sqrt(3) / r)   # cells of side 1/m <= r/sqrt(3): one point each
    cells, pts, misses = {}, [], 0
    while len(pts) < n and misses < 100000:
        p = [rng.random() for _ in range(3)]
        c = [min(m - 1, int(p[a] * m)) for a in range(3)]
        if far_enough(p, c, cells, m, r, periodic):
            cells[tuple(c)] = p
            pts.append(p)
            misses = 0
        else:
            misses += 1
    return pts


def far_enough(p, c, cells, m, r, periodic):
    for dx in range(-2, 3):
        for dy in range(-2, 3):
            for dz in range(-2, 3):
                q, shift = [c[0] + dx, c[1] + dy, c[2] + dz], [0, 0, 0]
                if periodic:
                    for a in range(3):
                        shift[a], q[a] = divmod(q[a], m)
                x = cells.get(tuple(q))
                if x is not None and sum((x[a] + shift[a] - p[a]) ** 2
                                         for a in range(3)) < r * r:
                    return False
    return True


def main(argv):
    kind, n, mode, seed, out = argv[1], int(argv[2]), argv[3], int(argv[4]), argv[-1]
    periodic = mode == 'periodic'
    box = [float(x) for x in argv[5].split(',')] if len(argv) == 7 else None
    rng = random.Random(seed)
    pts = jittered(n, rng) if kind == 'jittered' else poisson(n, periodic, rng)
    if mode == 'ball':
        pts = [p for p in pts if sum((x - 0.5) ** 2 for x in p) <= 0.25]
    if box:
        # scaled, then kept inside [0, box): rounding may land on box
        pts = [[min(p[a] * box[a], math.nextafter(box[a], 0)) for a in range(3)]
               for p in pts]
    with open(out, 'w') as f:
        f.write('{"periodic": %s, ' % ('true' if periodic else 'false'))
        if box:
            f.write('"box": [%s], ' % ', '.join('%.17g' % b for b in box))
        f.write('"points": [')
        f.write(', '.join('[%.17g, %.17g, %.17g]' % tuple(p) for p in pts))
        f.write(']}\n')
    print(out, len(pts))


if __name__ == '__main__':
    main(sys.argv)
