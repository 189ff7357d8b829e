"""Collision shapes of our own that envelope a link's real mesh: a few boxes and cylinders,
axis-aligned in the link frame, found by splitting the mesh greedily at the planes that most
lower how far the worst piece's shape reaches beyond the mesh's convex hull. Used by
generate_urdfs.py for the Meka arm and hand; reads binary STL and the
reference URDF's joint and collision origins, and never copies a mesh.

Every mesh triangle is clipped at the split planes, so each piece's shape holds its part of
the surface (hence of the solid): the union holds the whole mesh, not only its vertices.
Shapes grow by PAD on every side."""
import math, random, struct, xml.etree.ElementTree as ET

PAD = 0.003

# ---------------------------------------------------------------- small vector helpers
def sub(a, b): return (a[0]-b[0], a[1]-b[1], a[2]-b[2])
def add(a, b): return (a[0]+b[0], a[1]+b[1], a[2]+b[2])
def scale(a, s): return (a[0]*s, a[1]*s, a[2]*s)
def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return ((cy*cp, cy*sp*sr - sy*cr, cy*sp*cr + sy*sr),
            (sy*cp, sy*sp*sr + cy*cr, sy*sp*cr - cy*sr),
            (-sp, cp*sr, cp*cr))
def mat_mul(a, b): return tuple(tuple(sum(a[i][k]*b[k][j] for k in range(3)) for j in range(3)) for i in range(3))
def mat_vec(m, v): return tuple(sum(m[i][k]*v[k] for k in range(3)) for i in range(3))
class Pose:
    """Rigid transform x ↦ R x + t."""
    def __init__(self, R=((1,0,0),(0,1,0),(0,0,1)), t=(0,0,0)): self.R, self.t = R, tuple(t)
    def __mul__(self, o): return Pose(mat_mul(self.R, o.R), add(mat_vec(self.R, o.t), self.t))
    def apply(self, v): return add(mat_vec(self.R, v), self.t)
    def inverse(self):
        Rt = tuple(tuple(self.R[j][i] for j in range(3)) for i in range(3))
        return Pose(Rt, scale(mat_vec(Rt, self.t), -1))
def origin_pose(el):
    o = el.find('origin') if el is not None else None
    if o is None: return Pose()
    xyz = [float(x) for x in o.get('xyz', '0 0 0').split()]
    rpy = [float(x) for x in o.get('rpy', '0 0 0').split()]
    return Pose(rpy_matrix(*rpy), xyz)

# ---------------------------------------------------------------- reference files
def read_stl(path):
    """Triangles of a binary STL, metres."""
    data = open(path, 'rb').read()
    n = struct.unpack('<I', data[80:84])[0]
    if 84 + 50*n != len(data): raise ValueError(f'{path}: not a binary STL')
    tris = []
    for i in range(n):
        o = 84 + 50*i + 12
        tris.append(tuple(struct.unpack('<3f', data[o+12*k:o+12*k+12]) for k in range(3)))
    return tris

class Reference:
    """The reference URDF: each link's collision mesh in its link frame, and link poses at
    zero joint positions relative to a chosen link."""
    def __init__(self, urdf_path, package_root):
        self.root = ET.parse(urdf_path).getroot()
        self.package_root = package_root
        self.parent = {}
        for j in self.root.findall('joint'):
            self.parent[j.find('child').get('link')] = (j.find('parent').get('link'), origin_pose(j))
    def pose(self, link, relative_to):
        """relative_to_from_link at zero joint positions."""
        def from_root(l):
            p = Pose()
            while l in self.parent:
                parent, o = self.parent[l]; p = o * p; l = parent
            return p
        return from_root(relative_to).inverse() * from_root(link)
    def mesh(self, link):
        """Triangles of `link`'s collision mesh in its link frame."""
        for l in self.root.findall('link'):
            if l.get('name') != link: continue
            c = l.find('collision'); m = c.find('geometry/mesh')
            path = m.get('filename').replace('package://meka_description/', self.package_root + '/')
            o = origin_pose(c)
            return [tuple(o.apply(v) for v in t) for t in read_stl(path)]
        raise KeyError(link)

def transformed(tris, pose): return [tuple(pose.apply(v) for v in t) for t in tris]

# ---------------------------------------------------------------- clipping
def clip(poly, axis, t, keep_below):
    """The part of convex polygon `poly` with coordinate `axis` ≤ t (or ≥ t)."""
    out = []
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i+1) % n]
        da = (t - a[axis]) if keep_below else (a[axis] - t)
        db = (t - b[axis]) if keep_below else (b[axis] - t)
        if da >= 0: out.append(a)
        if (da >= 0) != (db >= 0):
            s = da / (da - db)
            p = [a[k] + (b[k]-a[k])*s for k in range(3)]; p[axis] = t
            out.append(tuple(p))
    return out
def clip_all(polys, axis, t, keep_below):
    return [c for c in (clip(p, axis, t, keep_below) for p in polys) if len(c) >= 3]

# ---------------------------------------------------------------- shapes
def min_circle(pts):
    """Smallest enclosing circle (Welzl, iterative, seeded shuffle): (cx, cy, r)."""
    pts = list(set(pts)); random.Random(7).shuffle(pts)
    def circ2(a, b): c = ((a[0]+b[0])/2, (a[1]+b[1])/2); return (c[0], c[1], math.dist(a, c))
    def circ3(a, b, c):
        ax, ay, bx, by, cx, cy = *a, *b, *c
        d = 2*(ax*(by-cy) + bx*(cy-ay) + cx*(ay-by))
        if abs(d) < 1e-18: return max((circ2(a, b), circ2(a, c), circ2(b, c)), key=lambda z: z[2])
        ux = ((ax*ax+ay*ay)*(by-cy) + (bx*bx+by*by)*(cy-ay) + (cx*cx+cy*cy)*(ay-by)) / d
        uy = ((ax*ax+ay*ay)*(cx-bx) + (bx*bx+by*by)*(ax-cx) + (cx*cx+cy*cy)*(bx-ax)) / d
        return (ux, uy, math.dist((ux, uy), a))
    inside = lambda c, p: math.dist((c[0], c[1]), p) <= c[2] + 1e-12
    c = (pts[0][0], pts[0][1], 0.0)
    for i, p in enumerate(pts):
        if inside(c, p): continue
        c = (p[0], p[1], 0.0)
        for j in range(i):
            q = pts[j]
            if inside(c, q): continue
            c = circ2(p, q)
            for k in range(j):
                if not inside(c, pts[k]): c = circ3(p, q, pts[k])
    return c

def fibonacci_directions(n=600):
    ga = math.pi*(3 - math.sqrt(5)); out = []
    for i in range(n):
        z = 1 - 2*(i + 0.5)/n; r = math.sqrt(1 - z*z)
        out.append((r*math.cos(ga*i), r*math.sin(ga*i), z))
    return out
DIRECTIONS = fibonacci_directions()

def support(shape, u):
    """Support function of a shape: max over its points of u·x."""
    if shape[0] == 'box': return sum(u[k]*shape[1][k] + abs(u[k])*shape[2][k]/2 for k in range(3))
    _, c, a, r, length = shape
    return u[0]*c[0] + u[1]*c[1] + u[2]*c[2] + length/2*abs(u[a]) + r*math.sqrt(max(0.0, 1 - u[a]*u[a]))

class Hull:
    """The support function of a point set's convex hull on DIRECTIONS. A convex shape S
    reaches beyond the hull H by at most max_u (h_S(u) − h_H(u)) (the one-sided Hausdorff
    distance, sampled)."""
    def __init__(self, pts):
        pts = list(set(pts))
        self.h = [max(u[0]*v[0] + u[1]*v[1] + u[2]*v[2] for v in pts) for u in DIRECTIONS]
    def excess(self, shape):
        return max(support(shape, u) - h for u, h in zip(DIRECTIONS, self.h))

def volume(shape):
    return shape[2][0]*shape[2][1]*shape[2][2] if shape[0] == 'box' else math.pi*shape[3]**2*shape[4]

def shapes_holding(pts):
    """The padded bounding box and the padded cylinders along x, y and z holding `pts`."""
    lo = [min(v[k] for v in pts) for k in range(3)]; hi = [max(v[k] for v in pts) for k in range(3)]
    out = [('box', tuple((lo[k] + hi[k])/2 for k in range(3)), tuple(hi[k] - lo[k] + 2*PAD for k in range(3)))]
    for a in range(3):
        u, w = [k for k in range(3) if k != a]
        cx, cy, r = min_circle([(v[u], v[w]) for v in pts])
        c = [0, 0, 0]; c[a] = (lo[a] + hi[a])/2; c[u] = cx; c[w] = cy
        out.append(('cyl', tuple(c), a, r + PAD, hi[a] - lo[a] + 2*PAD))
    return out

def best_shape(polys, hull):
    """Of shapes_holding, the one reaching least beyond the link's hull (to 0.5 mm), then the
    smallest: (excess, volume, shape)."""
    pts = [v for p in polys for v in p]
    return min(((round(hull.excess(s)/5e-4), volume(s), s) for s in shapes_holding(pts)), key=lambda z: (z[0], z[1]))

def box_of(st):
    mn, mx = st
    return ('box', tuple((mn[k] + mx[k])/2 for k in range(3)), tuple(mx[k] - mn[k] + 2*PAD for k in range(3)))

def split_candidates(polys, hull, cylinders, step=0.004, min_piece=0.008):
    """Planes `step` apart along x, y and z, each scored by how far the better of a bounding
    box and three cylinders (about the piece's bounding-box centre) reaches beyond the hull on
    the worse side (a cheap stand-in for the fitted shapes): (score, axis, t), best first."""
    verts = list({v for p in polys for v in p})
    edges = set()
    for p in polys:
        for i in range(len(p)):
            a, b = p[i], p[(i+1) % len(p)]
            edges.add((a, b) if a < b else (b, a))
    lo = [min(v[k] for v in verts) for k in range(3)]; hi = [max(v[k] for v in verts) for k in range(3)]
    ctr = [(lo[k] + hi[k])/2 for k in range(3)]
    # Features: the coordinates, then the squared distance from the axes through the centre.
    def feats(v): return (v[0], v[1], v[2], (v[1]-ctr[1])**2 + (v[2]-ctr[2])**2, (v[0]-ctr[0])**2 + (v[2]-ctr[2])**2, (v[0]-ctr[0])**2 + (v[1]-ctr[1])**2)
    empty = ([math.inf]*6, [-math.inf]*6)
    def merge(a, b): return ([min(x, y) for x, y in zip(a[0], b[0])], [max(x, y) for x, y in zip(a[1], b[1])])
    def point(f): return (list(f), list(f))
    def score(st):
        mn, mx = st
        shapes = [box_of((mn[:3], mx[:3]))]
        for a in range(3 if cylinders else 0):
            c = list(ctr); c[a] = (mn[a] + mx[a])/2
            shapes.append(('cyl', tuple(c), a, math.sqrt(mx[3+a]) + PAD, mx[a] - mn[a] + 2*PAD))
        return min(hull.excess(s) for s in shapes)
    out = []
    for axis in range(3):
        n_planes = int((hi[axis] - lo[axis]) / step)
        planes = [lo[axis] + step*(i + 0.5) + ((hi[axis] - lo[axis]) - step*n_planes)/2 for i in range(n_planes)]
        planes = [t for t in planes if t - lo[axis] >= min_piece and hi[axis] - t >= min_piece]
        if not planes: continue
        cross = [empty]*len(planes)
        for a, b in edges:
            x0, x1 = sorted((a[axis], b[axis]))
            for i, t in enumerate(planes):
                if x0 < t < x1:
                    s = (t - a[axis]) / (b[axis] - a[axis])
                    p = [a[k] + (b[k] - a[k])*s for k in range(3)]; p[axis] = t
                    cross[i] = merge(cross[i], point(feats(p)))
        fv = sorted((feats(v) for v in verts), key=lambda f: f[axis])
        pre, st = [], empty
        for f in fv: st = merge(st, point(f)); pre.append(st)
        suf, st = [None]*len(fv), empty
        for i in range(len(fv) - 1, -1, -1): st = merge(st, point(fv[i])); suf[i] = st
        j = 0
        for i, t in enumerate(planes):
            while j < len(fv) and fv[j][axis] <= t: j += 1
            if j == 0 or j == len(fv): continue
            left, right = merge(pre[j-1], cross[i]), merge(suf[j], cross[i])
            out.append((max(score(left), score(right)), axis, t))
    out.sort()
    return out

def fit(tris, cylinders, max_pieces=10, target=0.006, tried=20):
    """Greedy decomposition of a mesh (triangles) into at most `max_pieces` shapes: while the
    worst piece reaches more than `target` beyond the mesh's hull, split it at the plane (of
    the `tried` best by split_candidates) that most lowers the worse of its two halves'
    reach; stop when no plane lowers it (or keeps it and saves volume). Returns (worst reach beyond the hull, volume, shapes)."""
    polys = [list(t) for t in tris]
    hull = Hull([v for t in tris for v in t])
    pieces = [(best_shape(polys, hull), polys)]
    while len(pieces) < max_pieces:
        i = max(range(len(pieces)), key=lambda i: pieces[i][0][0])
        (exc, vol, _), ps = pieces[i]
        if exc*5e-4 <= target: break
        best = None
        for _, axis, t in split_candidates(ps, hull, cylinders)[:tried]:
            a, b = clip_all(ps, axis, t, True), clip_all(ps, axis, t, False)
            if not a or not b: continue
            sa, sb = best_shape(a, hull), best_shape(b, hull)
            key = (max(sa[0], sb[0]), sa[1] + sb[1])
            if best is None or key < best[0]: best = (key, (sa, a), (sb, b))
        # Take a split that lowers the worst reach, or (a plateau move the next split may
        # profit from) keeps it and saves at least 1 % of the piece's volume.
        if best is None or best[0][0] > exc or (best[0][0] == exc and best[0][1] > 0.99*vol): break
        pieces[i:i+1] = [best[1], best[2]]
    shapes = [p[0][2] for p in pieces]
    return max(hull.excess(s) for s in shapes), sum(volume(s) for s in shapes), shapes

def envelope(tris, max_pieces=10):
    """The better (least reach beyond the hull, then fewest shapes) of the fits whose split
    planes are scored by boxes alone and by boxes and cylinders."""
    fits = [fit(tris, c, max_pieces) for c in (False, True)]
    return min(fits, key=lambda f: (round(f[0], 4), len(f[2]), f[1]))

# ---------------------------------------------------------------- URDF output and inertia
def inside(shape, v, eps=0.0):
    if shape[0] == 'box':
        _, c, s = shape
        return all(abs(v[k]-c[k]) <= s[k]/2 + eps for k in range(3))
    _, c, a, r, length = shape
    u, w = [k for k in range(3) if k != a]
    return abs(v[a]-c[a]) <= length/2 + eps and (v[u]-c[u])**2 + (v[w]-c[w])**2 <= (r+eps)**2

def mass_properties(shapes, mass, h=0.0025):
    """Centre of mass and inertia tensor (about it, link axes) of the union of `shapes` at
    uniform density, on a grid of cell `h`."""
    def extent(s):
        if s[0] == 'box': return [(s[1][k]-s[2][k]/2, s[1][k]+s[2][k]/2) for k in range(3)]
        _, c, a, r, length = s
        return [(c[k]-length/2, c[k]+length/2) if k == a else (c[k]-r, c[k]+r) for k in range(3)]
    ex = [extent(s) for s in shapes]
    lo = [min(e[k][0] for e in ex) for k in range(3)]; hi = [max(e[k][1] for e in ex) for k in range(3)]
    n = [max(1, int(math.ceil((hi[k]-lo[k])/h))) for k in range(3)]
    pts = []
    for i in range(n[0]):
        x = lo[0] + (i+0.5)*(hi[0]-lo[0])/n[0]
        for j in range(n[1]):
            y = lo[1] + (j+0.5)*(hi[1]-lo[1])/n[1]
            for k in range(n[2]):
                p = (x, y, lo[2] + (k+0.5)*(hi[2]-lo[2])/n[2])
                if any(inside(s, p) for s in shapes): pts.append(p)
    m = mass / len(pts)
    com = tuple(sum(p[k] for p in pts)/len(pts) for k in range(3))
    cell = [((hi[k]-lo[k])/n[k])**2/12 for k in range(3)]
    I = [[0.0]*3 for _ in range(3)]
    for p in pts:
        d = sub(p, com)
        for a in range(3):
            for b in range(3):
                I[a][b] += m*((d[0]**2+d[1]**2+d[2]**2 if a == b else 0) - d[a]*d[b])
    for a in range(3):
        I[a][a] += mass*sum(cell[k] for k in range(3) if k != a)
    return com, I

def urdf_origin_and_geometry(shape):
    """(xyz, rpy, geometry element) of a shape; URDF cylinders run along z."""
    if shape[0] == 'box': return shape[1], (0, 0, 0), ('box', shape[2])
    _, c, a, r, length = shape
    rpy = [(0, math.pi/2, 0), (math.pi/2, 0, 0), (0, 0, 0)][a]
    return c, rpy, ('cylinder', (r, length))
