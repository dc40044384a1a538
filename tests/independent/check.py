#!/usr/bin/env python3
"""check.py IN.json OUT.json [--min-dihedral D] [--max-impact F] [--hull]
                [--max-peeled S]

An oracle that shares no code with desliver: plain Python, its own
geometry, its own nearest-neighbour search. It checks a `desliver clean`
output against the input it came from:

- every tet positively oriented; no face in more than two tets; periodic
  meshes: every face in exactly two tets, volumes summing to the cell's;
- every interior face locally Delaunay (the opposite vertex of one tet is
  not inside the circumsphere of the other), which makes the whole mesh
  Delaunay for its points;
- the impact bound against the ORIGINAL points: |p - p'| <= F N(p), N(p)
  from the input; and the output's own figures (max_impact_used,
  moved_points, quality.after.min_dihedral.min) against ours;
- with --hull (bounded, no peeling): every point is a vertex, and the
  boundary faces close up and are locally convex, so the tets tile the
  convex hull;
- with --min-dihedral D: no tet below D degrees;
- with --max-peeled S: the output's own count of peeled tets is at most
  the share S of the tets before peeling (its tets plus the peeled ones).

Prints one line of figures; exits 1 on the first class of failure found
(all failures are listed)."""
import json
import math
import sys
from collections import defaultdict

# face i of a tet (a b c d) is opposite vertex i, oriented outward when
# the tet is positively oriented
FACES = ((1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1))
EDGES = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0])


def orient(a, b, c, d):
    """Six times the signed volume of abcd."""
    return dot(sub(b, a), cross(sub(c, a), sub(d, a)))


def min_dihedral(p):
    """Smallest dihedral angle in degrees, from the two face normals at
    each edge."""
    best = 180.0
    for i, j in EDGES:
        k, l = [m for m in range(4) if m not in (i, j)]
        e = sub(p[j], p[i])
        n1 = cross(e, sub(p[k], p[i]))
        n2 = cross(e, sub(p[l], p[i]))
        c = dot(n1, n2) / math.sqrt(dot(n1, n1) * dot(n2, n2))
        best = min(best, math.degrees(math.acos(max(-1.0, min(1.0, c)))))
    return best


def inside_sphere(a, b, c, d, e):
    """How far e is inside the circumsphere of positively oriented abcd,
    relative to the tet's size: > 0 inside, < 0 outside."""
    ctr, r2 = circumsphere(a, b, c, d)
    q = sub(e, ctr)
    return (r2 - dot(q, q)) / r2


def circumsphere(a, b, c, d):
    u, v, w = sub(b, a), sub(c, a), sub(d, a)
    vw, wu, uv = cross(v, w), cross(w, u), cross(u, v)
    den = 2.0 * dot(u, vw)
    x = [(dot(u, u) * vw[k] + dot(v, v) * wu[k] + dot(w, w) * uv[k]) / den
         for k in range(3)]
    return (a[0] + x[0], a[1] + x[1], a[2] + x[2]), dot(x, x)


class Mesh:
    def __init__(self, out):
        self.pts = out['points']
        self.tets = out['tetrahedra']
        self.periodic = bool(out.get('periodic', False))
        self.box = out.get('box', [1.0, 1.0, 1.0]) if self.periodic else None
        self.offs = out.get('offsets') if self.periodic else None

    def corner(self, t, k):
        p = self.pts[self.tets[t][k]]
        if not self.periodic:
            return tuple(p)
        o = self.offs[t][k]
        return tuple(p[a] + o[a] * self.box[a] for a in range(3))

    def corners(self, t):
        return [self.corner(t, k) for k in range(4)]

    def face_key(self, t, f):
        """A face named by its points and their offsets relative to the
        face's first point, so that the two periodic copies of one face
        get the same name."""
        zero = (0, 0, 0)
        vs = sorted((self.tets[t][k],
                     tuple(self.offs[t][k]) if self.periodic else zero)
                    for k in FACES[f])
        base = vs[0][1]
        return tuple((i, tuple(o[a] - base[a] for a in range(3)))
                     for i, o in vs)


def check_tets(m, fails):
    vol, worst, faces = 0.0, 90.0, defaultdict(list)
    for t in range(len(m.tets)):
        x = m.corners(t)
        v = orient(*x) / 6.0
        if not v > 0:
            fails.append('tetrahedra[%d]: volume %.17g, not positive' % (t, v))
        vol += v
        worst = min(worst, min_dihedral(x))
        for f in range(4):
            faces[m.face_key(t, f)].append((t, f))
    for key, users in faces.items():
        if len(users) > 2:
            fails.append('face %s in %d tets' % (key, len(users)))
        elif len(users) == 1 and m.periodic:
            fails.append('periodic face %s in one tet only' % (key,))
    return vol, worst, faces


def translated_apex(m, ta, fa, tb, fb):
    """The vertex of tb opposite face fb, moved by the translation that
    lays tb's copy of the face onto ta's (zero for bounded meshes)."""
    a0 = m.corner(ta, FACES[fa][0])
    ia = m.tets[ta][FACES[fa][0]]
    target = sorted(m.corner(ta, k) for k in FACES[fa])
    for k in FACES[fb]:
        if m.tets[tb][k] != ia:
            continue
        s = sub(a0, m.corner(tb, k))
        moved = sorted(tuple(c + s[a] for a, c in enumerate(m.corner(tb, j)))
                       for j in FACES[fb])
        if all(max(abs(p - q) for p, q in zip(u, w)) < 1e-9 * (1 + max(map(abs, u)))
               for u, w in zip(moved, target)):
            e = m.corner(tb, fb)
            return tuple(e[a] + s[a] for a in range(3))
    return None


def check_delaunay(m, faces, fails):
    worst = -math.inf
    for key, users in faces.items():
        if len(users) != 2:
            continue
        (ta, fa), (tb, fb) = users
        e = translated_apex(m, ta, fa, tb, fb)
        if e is None:
            fails.append('face %s: its two tets do not meet there' % (key,))
            continue
        r = inside_sphere(*m.corners(ta), e)
        worst = max(worst, r)
        if r > 1e-9:
            fails.append('face %s: not locally Delaunay (%.3g inside)'
                         % (key, r))
    return worst


def check_hull(m, faces, fails):
    """Bounded, nothing peeled: the boundary faces close up and turn
    convex at every edge, and every point is used: the tets tile the
    convex hull."""
    used = set(i for t in m.tets for i in t)
    if len(used) != len(m.pts):
        fails.append('%d points in no tet' % (len(m.pts) - len(used)))
    edge_faces = defaultdict(list)
    for users in faces.values():
        if len(users) != 1:
            continue
        t, f = users[0]
        tri = [m.tets[t][k] for k in FACES[f]]
        for a in range(3):
            edge_faces[(tri[a], tri[(a + 1) % 3])].append(tri)
    for (i, j), tris in edge_faces.items():
        back = edge_faces.get((j, i), [])
        if len(tris) != 1 or len(back) != 1:
            fails.append('boundary edge (%d, %d): not closed' % (i, j))
            continue
        far = [v for v in back[0] if v not in (i, j)][0]
        a, b, c = (tuple(m.pts[v]) for v in tris[0])
        scale = max(abs(x) for x in a + b + c) + 1e-300
        if orient(a, b, c, tuple(m.pts[far])) > 1e-12 * scale ** 3:
            fails.append('boundary edge (%d, %d): not convex' % (i, j))


class Grid:
    """Nearest-neighbour distances in the input, by a bucket grid (its own,
    periodic with wrapping)."""

    def __init__(self, pts, box):
        self.pts, self.box = pts, box
        lo = [min(p[a] for p in pts) for a in range(3)]
        hi = [max(p[a] for p in pts) for a in range(3)]
        self.lo = [0.0] * 3 if box else lo
        ext = list(box) if box else [hi[a] - lo[a] for a in range(3)]
        n = len(pts)
        big = max(ext)
        self.h = max((max(ext[0], 1e-3 * big) * max(ext[1], 1e-3 * big) *
                      max(ext[2], 1e-3 * big) / n) ** (1 / 3), big / n)
        self.n = [max(1, int(math.ceil(ext[a] / self.h))) for a in range(3)]
        self.cells = defaultdict(list)
        for i, p in enumerate(pts):
            self.cells[self.cell(p)].append(i)

    def cell(self, p):
        return tuple(min(self.n[a] - 1, int((p[a] - self.lo[a]) / self.h))
                     for a in range(3))

    def nearest(self, i):
        p, c = self.pts[i], self.cell(self.pts[i])
        best, r = math.inf, 1
        while True:
            for d in shell(r):
                q = [c[a] + d[a] for a in range(3)]
                shift = [0.0] * 3
                if self.box:
                    for a in range(3):
                        w, q[a] = divmod(q[a], self.n[a])
                        shift[a] = w * self.box[a]
                for j in self.cells.get(tuple(q), ()):
                    if j == i and shift == [0.0] * 3:
                        continue
                    x = self.pts[j]
                    best = min(best, math.sqrt(sum(
                        (x[a] + shift[a] - p[a]) ** 2 for a in range(3))))
            # every point within (r - 1) h has been seen
            if best <= (r - 1) * self.h or r > max(self.n) + 1:
                return best
            r += 1


def shell(r):
    """Cell offsets at Chebyshev distance r (all of them within 1)."""
    for dx in range(-r, r + 1):
        for dy in range(-r, r + 1):
            for dz in range(-r, r + 1):
                if r == 1 or max(abs(dx), abs(dy), abs(dz)) == r:
                    yield dx, dy, dz


def check_impact(inp, out, phi, fails):
    p0, p1 = inp['points'], out['points']
    if len(p0) != len(p1):
        fails.append('%d points in, %d out' % (len(p0), len(p1)))
        return 0.0, 0
    grid = Grid(p0, out.get('box', [1.0, 1.0, 1.0]) if out.get('periodic')
                else None)
    worst, moved = 0.0, 0
    for i in range(len(p0)):
        d = math.sqrt(sum((p1[i][a] - p0[i][a]) ** 2 for a in range(3)))
        if d > 0:
            moved += 1
            worst = max(worst, d / grid.nearest(i))
    if worst > phi * (1 + 1e-9):
        fails.append('impact %.17g above %g' % (worst, phi))
    return worst, moved


def main(argv):
    args = argv[1:]
    opt = {'--min-dihedral': None, '--max-impact': 0.2, '--max-peeled': None}
    hull = '--hull' in args
    for k in opt:
        if k in args:
            opt[k] = float(args[args.index(k) + 1])
    inp, out = json.load(open(args[0])), json.load(open(args[1]))
    m, fails = Mesh(out), []
    vol, worst, faces = check_tets(m, fails)
    ins = check_delaunay(m, faces, fails)
    if hull:
        check_hull(m, faces, fails)
    if m.periodic:
        cell = m.box[0] * m.box[1] * m.box[2]
        if abs(vol - cell) > 1e-9 * cell:
            fails.append('volume %.17g, cell %.17g' % (vol, cell))
    impact, moved = check_impact(inp, out, opt['--max-impact'], fails)
    rep = out['quality']['after']['min_dihedral']['min']
    if abs(rep - worst) > 1e-6:
        fails.append('reported min dihedral %.17g, ours %.17g' % (rep, worst))
    if abs(out['max_impact_used'] - impact) > 1e-9:
        fails.append('reported impact %.17g, ours %.17g'
                     % (out['max_impact_used'], impact))
    if out['moved_points'] != moved:
        fails.append('reported %d moved points, ours %d'
                     % (out['moved_points'], moved))
    if opt['--min-dihedral'] is not None and worst < opt['--min-dihedral']:
        fails.append('min dihedral %.6f below %g' % (worst,
                                                      opt['--min-dihedral']))
    peeled = out.get('peeled', 0)
    share = peeled / float(len(m.tets) + peeled) if m.tets else 0.0
    if opt['--max-peeled'] is not None and share > opt['--max-peeled']:
        fails.append('%d tets peeled, %.4f of them, above %g'
                     % (peeled, share, opt['--max-peeled']))
    print('tets %d  volume %.12f  min dihedral %.4f  impact %.6f  moved %d  '
          'peeled %s  worst insphere %.2e' % (len(m.tets), vol, worst, impact,
                                              moved, out.get('peeled'), ins))
    for f in fails[:20]:
        print('FAIL', f)
    if len(fails) > 20:
        print('FAIL ... %d more' % (len(fails) - 20))
    return 1 if fails else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
