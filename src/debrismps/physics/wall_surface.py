"""Walls by their surface (``[numerics] wall_model = "surface"``): what the walls give a fluid
particle's number density, pressure gradient and collisions, from the signed distance and
normal of their surfaces (``surface_distance``, the shapes of ``geometry.shapes``) instead
of from the wall particles on the lattice.

A wall particle on the lattice under a surface that crosses it stands on a staircase, and a
fluid particle sees its number density, its push and its collisions jump from step to step
(docs/walls.md, "Walls that cross the lattice"). Here each wall within reach of particle i
lays under it the wall particles' lattice along its plane at i's nearest surface point:
layers (m + 1/2) d0 behind that plane, the lattice's offsets along it, which slide with i
along the wall but keep their depth, so that the points push harder as i nears the wall, as
fixed wall particles do (``virtual_wall_sums``). Along an edge or in a corner each wall's
lattice is laid along the normal of a wall next to it at a right angle (``_tangents_at``) and
anchored to that wall's surface (``_anchored``), so that the two meet as the wall particles'
lattices do; a place behind several walls is shared among their points, each by how deep
behind its own wall it lies (``_share``: a partition of unity, so that a point two lattices
share counts once, and two lattices that cannot meet, at an edge of another angle, blend
over a band about BLEND d0 wide instead of leaving gaps and overlaps). Under a plane the
sums are a smooth function of the particle's distance alone, whatever the plane's angle;
where a flat wall lies along the lattice they are the wall particles' sums at any distance.
A point counts where it lies in its wall's solid, or behind it as i sees it: where the
segment from i passes through a box (``seen_distance``), so that a plate thinner than re is
a wall to the fluid on either side of it as a half-space is, while past a box's convex edge
nothing counts that i sees around it.

* number density: n_i = sum over the fluid neighbours of w_ij + sum_k w(|r_k|);
* pressure gradient: each point pushes along the normal n of the wall, r_k -> P r_k =
  (r_k . n) n as a wall particle does (``wall_pressure = "normal"``); next to two walls
  (along an edge) or three (in a corner) along the span of their normals, P the projection
  on the normals of the walls within reach of i, so that nothing is pushed along a wall and
  the points' sum balances the fluid's where the neighbourhood is complete. The pressure
  there is the fluid's at i continued into the wall with the hydrostatic term along that
  span, p_k = max(p~_i + rho g . P r_k, 0) (along the normals only: along a bed the body
  force's part down the slope is not held by a pressure; floored at 0 as the equation of
  state is). p~_i is the pressure at the surface point nearest to i, from i's and its fluid
  neighbours' pressures each carried there with the hydrostatic term and weighted by their
  distance to it (``operators.gradient.hydrostatic_estimate``: Adami, Hu & Adams 2012, their
  wall particle's pressure, at a point of the surface), carried back to i along the normal.
  i weighs most: as it nears the wall its own pressure rises and so does the push back, and
  its neighbours keep a particle whose own pressure is 0 pushed back (docs/walls.md). The
  gradient along the walls, which the projection cuts by the points' share of the moment, is
  solved with
  M = I - (Ds/n0) sum_k t_k (x) t_k w_k/|r_k|^2, t_k = r_k - P r_k
  (``operators.gradient.renormalised``): a pressure linear along the wall has its gradient
  back, and a hydrostatic one is exact next to a wall of any angle, along its edges and in
  its corners;
* collisions: with each wall whose surface lies nearer than the collision distance less
  d0/2 (where a wall particle of the first layer would be within the collision distance),
  along its normal and only while i approaches it (``collision.wall_collision_impulse``).

The wall particles stay: the law's, the viscous and the bed's terms take them as before.
"""

import math

import numpy as np
from numba import njit

from ..fastmath import FAST_MATH
from ..operators.gradient import moment_added
from ..operators.kernel import weight
from .collision import wall_collision_impulse

PLANE = 0  # parameters: a point of the plane, its unit normal
PARABOLOID = 1  # parameters: the vertex, the radius of curvature
BOX = 2  # parameters: the centre, the half-sizes, cos and sin of the turn about z
# parameters: x and y of the first node, the spacings dx and dy, the nodes along x and y, the
# row its heights start at (``NO_GROUND`` where a node has no data)
HEIGHT_FIELD = 3
# parameters: x, y and z of the first node, the spacing, the nodes along x, y and z, the row
# its signed distances start at (node (i, j, k) the (i ny + j) nz + k-th)
GRID = 4
PARAMETERS = 8
# A grid's samples follow the walls' rows of ``parameters``, PARAMETERS to a row: sample k of
# a grid whose samples start at row r is parameters[r + k // 8, k % 8]. The column of a
# shape's row that holds r:
FIRST_ROW = {HEIGHT_FIELD: 6, GRID: 7}
NO_GROUND = 1e30  # a height of -NO_GROUND has no ground; a distance of NO_GROUND, no surface


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def _sample(p, first, k):
    return p[first + k // PARAMETERS, k % PARAMETERS]


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def height_at(p, w, x, y):
    """(h, h_x, h_y) of the height field of row w at (x, y): bilinear between its nodes,
    constant past the outer ones (its gradient 0 there); h = -NO_GROUND where a corner of the
    cell has no data."""
    nx = int(p[w, 4])
    ny = int(p[w, 5])
    first = int(p[w, 6])
    u = min(max((x - p[w, 0]) / p[w, 2], 0.0), nx - 1.0)
    v = min(max((y - p[w, 1]) / p[w, 3], 0.0), ny - 1.0)
    i = min(int(u), max(nx - 2, 0))
    j = min(int(v), max(ny - 2, 0))
    i1 = min(i + 1, nx - 1)
    j1 = min(j + 1, ny - 1)
    s = u - i
    t = v - j
    z00 = _sample(p, first, j * nx + i)
    z10 = _sample(p, first, j * nx + i1)
    z01 = _sample(p, first, j1 * nx + i)
    z11 = _sample(p, first, j1 * nx + i1)
    if min(min(z00, z10), min(z01, z11)) <= -0.5 * NO_GROUND:
        return -NO_GROUND, 0.0, 0.0
    h = (1 - s) * (1 - t) * z00 + s * (1 - t) * z10 + (1 - s) * t * z01 + s * t * z11
    hx = 0.0
    hy = 0.0
    if x - p[w, 0] > 0.0 and x - p[w, 0] < (nx - 1) * p[w, 2]:
        hx = ((1 - t) * (z10 - z00) + t * (z11 - z01)) / p[w, 2]
    if y - p[w, 1] > 0.0 and y - p[w, 1] < (ny - 1) * p[w, 3]:
        hy = ((1 - s) * (z01 - z00) + s * (z11 - z10)) / p[w, 3]
    return h, hx, hy


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def _height_field_distance(p, w, x, y, z):
    """(d, n) under the height field of row w: d = (z - h) / sqrt(1 + |grad h|^2), n = (-h_x,
    -h_y, 1) / sqrt(1 + |grad h|^2); NO_GROUND and (0, 0, 1) where it has no ground."""
    h, hx, hy = height_at(p, w, x, y)
    if h <= -0.5 * NO_GROUND:
        return NO_GROUND, 0.0, 0.0, 1.0
    norm = math.sqrt(1.0 + hx * hx + hy * hy)
    return (z - h) / norm, -hx / norm, -hy / norm, 1.0 / norm


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def _grid_distance(p, w, x, y, z):
    """(d, n) of the signed-distance grid of row w: d trilinear between its nodes, n its
    gradient, normalised (exact where the distance is linear, as in front of or behind a
    flat face); past the grid's box, the value at the nearest point of the box plus the
    distance to it (a bound from below: the grid reaches past the walls' reach)."""
    h = p[w, 3]
    nx = int(p[w, 4])
    ny = int(p[w, 5])
    nz = int(p[w, 6])
    first = int(p[w, 7])
    u = (x - p[w, 0]) / h
    v = (y - p[w, 1]) / h
    t = (z - p[w, 2]) / h
    uc = min(max(u, 0.0), nx - 1.0)
    vc = min(max(v, 0.0), ny - 1.0)
    tc = min(max(t, 0.0), nz - 1.0)
    beyond = h * math.sqrt((u - uc) ** 2 + (v - vc) ** 2 + (t - tc) ** 2)
    i = min(int(uc), nx - 2)
    j = min(int(vc), ny - 2)
    k = min(int(tc), nz - 2)
    a = uc - i
    b = vc - j
    c = tc - k
    row = (i * ny + j) * nz + k
    d000 = _sample(p, first, row)
    d001 = _sample(p, first, row + 1)
    d010 = _sample(p, first, row + nz)
    d011 = _sample(p, first, row + nz + 1)
    d100 = _sample(p, first, row + ny * nz)
    d101 = _sample(p, first, row + ny * nz + 1)
    d110 = _sample(p, first, row + ny * nz + nz)
    d111 = _sample(p, first, row + ny * nz + nz + 1)
    low = (1 - b) * (1 - c) * d000 + b * (1 - c) * d010 + (1 - b) * c * d001 + b * c * d011
    high = (1 - b) * (1 - c) * d100 + b * (1 - c) * d110 + (1 - b) * c * d101 + b * c * d111
    d = (1 - a) * low + a * high
    gx = (high - low) / h
    gy = ((1 - a) * ((1 - c) * (d010 - d000) + c * (d011 - d001))
          + a * ((1 - c) * (d110 - d100) + c * (d111 - d101))) / h
    gz = ((1 - a) * ((1 - b) * (d001 - d000) + b * (d011 - d010))
          + a * ((1 - b) * (d101 - d100) + b * (d111 - d110))) / h
    norm = math.sqrt(gx * gx + gy * gy + gz * gz)
    if norm < 1e-12:
        return d + beyond, 0.0, 0.0, 1.0
    return d + beyond, gx / norm, gy / norm, gz / norm


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def _box_distance(p, w, x, y, z):
    """(d, n) of the box of row w: exact, outside (to the nearest point of a face, an edge or
    a corner) and inside (to the nearest face; of two faces as near, to within 1e-9 of the
    size, the first of x, y, z, and on a mid-plane the lower face: a plate whose mid-plane
    holds lattice points faces down its axis)."""
    c = p[w, 6]
    s = p[w, 7]
    ox = x - p[w, 0]
    oy = y - p[w, 1]
    lx = c * ox + s * oy  # the point in the box's own axes
    ly = -s * ox + c * oy
    lz = z - p[w, 2]
    # ties decided to within 1e-9 of the size, so that float noise in a lattice point's
    # coordinates does not choose the face
    tie = 1e-9 * max(p[w, 3], p[w, 4], p[w, 5])
    sx = 1.0 if lx > tie else -1.0
    sy = 1.0 if ly > tie else -1.0
    sz = 1.0 if lz > tie else -1.0
    qx = abs(lx) - p[w, 3]
    qy = abs(ly) - p[w, 4]
    qz = abs(lz) - p[w, 5]
    ex = max(qx, 0.0)
    ey = max(qy, 0.0)
    ez = max(qz, 0.0)
    outside = math.sqrt(ex * ex + ey * ey + ez * ez)
    if outside > 0.0:
        nx = sx * ex / outside
        ny = sy * ey / outside
        nz = sz * ez / outside
        d = outside
    elif qx >= qy - tie and qx >= qz - tie:
        nx, ny, nz, d = sx, 0.0, 0.0, qx
    elif qy >= qz - tie:
        nx, ny, nz, d = 0.0, sy, 0.0, qy
    else:
        nx, ny, nz, d = 0.0, 0.0, sz, qz
    return d, c * nx - s * ny, s * nx + c * ny, nz


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def surface_distance(code, parameters, w, x, y, z):
    """(d, n) of shape w (``code[w]``, ``parameters[w]``) at the point (x, y, z)."""
    p = parameters
    if code[w] == PLANE:
        nx = p[w, 3]
        ny = p[w, 4]
        nz = p[w, 5]
        return (x - p[w, 0]) * nx + (y - p[w, 1]) * ny + (z - p[w, 2]) * nz, nx, ny, nz
    if code[w] == BOX:
        return _box_distance(p, w, x, y, z)
    if code[w] == HEIGHT_FIELD:
        return _height_field_distance(p, w, x, y, z)
    if code[w] == GRID:
        return _grid_distance(p, w, x, y, z)
    dx = x - p[w, 0]
    dy = y - p[w, 1]
    slope_x = dx / p[w, 3]
    slope_y = dy / p[w, 3]
    stretch = math.sqrt(1.0 + slope_x * slope_x + slope_y * slope_y)
    height = (dx * dx + dy * dy) / (2.0 * p[w, 3])
    return ((z - p[w, 2] - height) / stretch, -slope_x / stretch, -slope_y / stretch,
            1.0 / stretch)


@njit(cache=True)
def heights(parameters, x, y):
    """(h, h_x, h_y) of the height field of row 0 at each point (x, y) (the builders')."""
    h = np.empty(len(x))
    hx = np.empty(len(x))
    hy = np.empty(len(x))
    for k in range(len(x)):
        h[k], hx[k], hy[k] = height_at(parameters, 0, x[k], y[k])
    return h, hx, hy


@njit(cache=True)
def surface_distances(code, parameters, points):
    """(d, n) of shape 0 at each of ``points`` (the builders' loop)."""
    d = np.empty(len(points))
    n = np.empty((len(points), 3))
    for k in range(len(points)):
        d[k], n[k, 0], n[k, 1], n[k, 2] = surface_distance(code, parameters, 0, points[k, 0],
                                                           points[k, 1], points[k, 2])
    return d, n


# The width, in d0, of the band over which the lattices of two walls that do not meet share
# the solid between them (``_share``; docs/walls.md, "Edges at any angle").
BLEND = 0.25
MOST_WALLS = 63  # the walls within reach of a particle are the bits of one int64


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def walls_within(code, parameters, reach, x, y, z):
    """The walls whose surfaces lie nearer than ``reach`` to (x, y, z), as the bits of an
    integer (wall w: bit w)."""
    within = 0
    for w in range(code.shape[0]):
        d, _, _, _ = surface_distance(code, parameters, w, x, y, z)
        if d < reach:
            within |= 1 << w
    return within


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def nearest_surface(code, parameters, x, y, z):
    """(d, n) of the wall whose surface lies nearest to (x, y, z) (of two as near, the first
    listed)."""
    nearest, nx, ny, nz = surface_distance(code, parameters, 0, x, y, z)
    for w in range(1, code.shape[0]):
        d, mx, my, mz = surface_distance(code, parameters, w, x, y, z)
        if d < nearest:
            nearest, nx, ny, nz = d, mx, my, mz
    return nearest, nx, ny, nz


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def _slab(start, step, half, entry, leaving):
    """The interval of t in [entry, leaving] over which start + t step lies within
    [-half, half] along one axis (empty: entry > leaving)."""
    if step == 0.0:
        return (entry, leaving) if abs(start) <= half else (1.0, 0.0)
    a = (-half - start) / step
    b = (half - start) / step
    return max(entry, min(a, b)), min(leaving, max(a, b))


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def passes_through_box(p, w, x, y, z, ox, oy, oz, inset):
    """Whether the segment from (x, y, z) to (x + ox, y + oy, z + oz) passes through the box
    of row w less ``inset`` on every side (the slab test, in the box's own axes)."""
    c = p[w, 6]
    s = p[w, 7]
    sx = x - p[w, 0]
    sy = y - p[w, 1]
    entry, leaving = _slab(c * sx + s * sy, c * ox + s * oy, p[w, 3] - inset, 0.0, 1.0)
    entry, leaving = _slab(-s * sx + c * sy, -s * ox + c * oy, p[w, 4] - inset, entry, leaving)
    entry, leaving = _slab(z - p[w, 2], oz, p[w, 5] - inset, entry, leaving)
    return entry <= leaving


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def seen_distance(parameters, w, d, x, y, z, ox, oy, oz):
    """The signed distance d of the point (x, y, z) + (ox, oy, oz) to the box w as particle i
    at (x, y, z) sees it: where the segment from i passes through the box, the lesser of d
    and the point's distance behind the plane of the box's surface nearest to i,
    d_i + r . n_i (negative: the plane supports the convex box), so that a plate thinner than
    re is a wall to i as a half-space is, past its far face and within it. A plane's or a
    bowl's fluid side is convex: nothing in it lies behind them, and they need none of this."""
    if passes_through_box(parameters, w, x, y, z, ox, oy, oz, 0.0):
        di, nx, ny, nz = _box_distance(parameters, w, x, y, z)
        d = min(d, di + ox * nx + oy * ny + oz * nz)
    return d


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def _orthogonal_part(vx, vy, vz, ux, uy, uz, wx, wy, wz):
    """v less its parts along the unit vectors u and w (either may be 0)."""
    a = vx * ux + vy * uy + vz * uz
    b = vx * wx + vy * wy + vz * wz
    return vx - a * ux - b * wx, vy - a * uy - b * wy, vz - a * uz - b * wz


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def normals_within(code, parameters, within, x, y, z):
    """(u, v, w): an orthonormal basis (each vector or 0) of the span of the normals at
    (x, y, z) of the walls ``within`` (``walls_within``'s bits): one wall's normal, two along
    an edge, three (the whole space) in a corner."""
    ux = uy = uz = vx = vy = vz = wx = wy = wz = 0.0
    for k in range(code.shape[0]):
        if (within >> k) & 1:
            _, nx, ny, nz = surface_distance(code, parameters, k, x, y, z)
            ox, oy, oz = _orthogonal_part(nx, ny, nz, ux, uy, uz, vx, vy, vz)
            length = math.sqrt(ox * ox + oy * oy + oz * oz)
            if length > 1e-6:
                ox /= length
                oy /= length
                oz /= length
                if ux == 0.0 and uy == 0.0 and uz == 0.0:
                    ux, uy, uz = ox, oy, oz
                elif vx == 0.0 and vy == 0.0 and vz == 0.0:
                    vx, vy, vz = ox, oy, oz
                else:
                    wx, wy, wz = ox, oy, oz
    return ux, uy, uz, vx, vy, vz, wx, wy, wz


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def _tangents(nx, ny, nz):
    """Two unit vectors that span the plane normal to the unit vector n: along the wall,
    the lattice's axes where n is one of them."""
    ax = abs(nx)
    ay = abs(ny)
    az = abs(nz)
    if az >= ax and az >= ay:  # the axis after n's nearest, projected on the plane
        ex, ey, ez = 1.0, 0.0, 0.0
    elif ax >= ay:
        ex, ey, ez = 0.0, 1.0, 0.0
    else:
        ex, ey, ez = 0.0, 0.0, 1.0
    dot = ex * nx + ey * ny + ez * nz
    ax = ex - dot * nx
    ay = ey - dot * ny
    az = ez - dot * nz
    length = math.sqrt(ax * ax + ay * ay + az * az)
    ax /= length
    ay /= length
    az /= length
    return ax, ay, az, ny * az - nz * ay, nz * ax - nx * az, nx * ay - ny * ax


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def _tangents_at(code, parameters, within, wall, nx, ny, nz, x, y, z):
    """The tangents of wall ``wall``'s lattice under particle i at (x, y, z): the first along
    the normal of the first other wall within reach that is perpendicular to its normal n,
    where one is, so that the two walls' lattices can meet (``_anchored``); else
    ``_tangents``. (A lattice turned about the point under i keeps every point's distance
    from i, so the points' sums do not change where the tangents change.)"""
    for v in range(code.shape[0]):
        if v != wall and (within >> v) & 1:
            _, mx, my, mz = surface_distance(code, parameters, v, x, y, z)
            if abs(mx * nx + my * ny + mz * nz) < 1e-9:
                return mx, my, mz, ny * mz - nz * my, nz * mx - nx * mz, nx * my - ny * mx
    return _tangents(nx, ny, nz)


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def _anchored(code, parameters, within, wall, tx, ty, tz, d0, x, y, z):
    """The shift along the unit tangent t of wall ``wall``'s lattice under i at (x, y, z)
    that puts its points (k + 1/2) d0 from the surface of another wall within reach whose
    normal lies along t (the next wall of an edge or a corner), so that the two walls'
    lattices meet as the wall particles' do; 0 where none does. The lattice slides with i:
    the shift's jumps by d0 leave its points where they were."""
    for v in range(code.shape[0]):
        if v != wall and (within >> v) & 1:
            s, nx, ny, nz = surface_distance(code, parameters, v, x, y, z)
            along = nx * tx + ny * ty + nz * tz
            if abs(along) > 1.0 - 1e-9:
                gap = 0.5 * d0 - s
                gap -= d0 * math.floor(gap / d0 + 0.5)  # in [-d0/2, d0/2)
                return gap if along > 0.0 else -gap
    return 0.0


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def _share(code, parameters, within, wall, depth, x, y, z, ox, oy, oz, blend):
    """The share of the point (x, y, z) + (ox, oy, oz), ``depth`` (< 0) behind wall ``wall``'s
    plane, that counts for that wall: exp(-depth/blend) over the sum of exp(-d_v/blend) over
    the walls within reach that the point lies behind as particle i at (x, y, z) sees them
    (``seen_distance``), d_v its depth behind each. The shares of a place that several walls'
    lattices cover add up to 1 (a partition of unity): where two walls meet at a right angle
    their lattices share the place's point and it counts once; where they meet at another
    angle their lattices do not meet, and each counts the more, the deeper behind its own
    wall the point lies, over a band about a blend wide between them."""
    total = 1.0
    for v in range(code.shape[0]):
        if v != wall and (within >> v) & 1:
            d, _, _, _ = surface_distance(code, parameters, v, x + ox, y + oy, z + oz)
            if code[v] == BOX:
                d = seen_distance(parameters, v, d, x, y, z, ox, oy, oz)
            total += math.exp((depth - d) / blend) if d <= 0.0 else 0.0
    return 1.0 / total


@njit(fastmath=FAST_MATH, cache=True)
def virtual_wall_sums(position, code, parameters, d0, re, body_force, density,
                      pressure_i, shift, gradient, i):
    """The virtual wall points' sums at particle i: (sum w, then, with ``gradient``, the
    points' part of the gradient sum, sum f (p_k + shift) P r with f = w/|r|^2, P the
    projection on the normals of the walls within reach of i (``normals_within``) and
    p_k = max(p~_i + rho g . P r, 0) (``pressure_i`` = p~_i, the wall's pressure estimated
    at i's nearest surface point and carried to i; ``shift`` = -p_ref of the gradient's
    form), and the six components t00, t01, t02, t11, t12, t22 of the moment sum
    f t (x) t, t = r - P r); zeros beyond the walls' reach.

    Each wall within reach lays under i the wall particles' lattice along its plane at i's
    nearest surface point: layers (m + 1/2) d0 behind it, the lattice's offsets along it
    (laid along and anchored to the next wall of an edge or a corner at a right angle,
    ``_tangents_at``, ``_anchored``), so that the points keep the wall particles' geometry
    along the normal (their push grows as i nears the wall). A point counts where it lies in
    its wall's solid or behind it as i sees it (``seen_distance``: past a thin plate, not past
    a convex edge), by its share of the place among the walls it lies behind (``_share``)."""
    x = position[i, 0]
    y = position[i, 1]
    z = position[i, 2]
    zs = 0.0
    cx = cy = cz = 0.0
    t00 = t01 = t02 = t11 = t12 = t22 = 0.0
    within = walls_within(code, parameters, re + 0.5 * d0, x, y, z)
    if within != 0:
        ux, uy, uz, vx, vy, vz, wx, wy, wz = normals_within(code, parameters, within, x, y, z)
        layers = int(math.ceil(re / d0))
        for wall in range(code.shape[0]):
            if not (within >> wall) & 1:
                continue
            s, nx, ny, nz = surface_distance(code, parameters, wall, x, y, z)
            ax, ay, az, bx, by, bz = _tangents_at(code, parameters, within, wall, nx, ny, nz,
                                                  x, y, z)
            shift_a = _anchored(code, parameters, within, wall, ax, ay, az, d0, x, y, z)
            shift_b = _anchored(code, parameters, within, wall, bx, by, bz, d0, x, y, z)
            for m in range(layers + 1):
                depth = -(m + 0.5) * d0
                along = depth - s  # the layer's offset from i along the normal
                if along <= -re:
                    break
                disc = re * re - along * along  # the layer's points within re: a disc
                for a in range(int(math.ceil((-math.sqrt(disc) - shift_a) / d0)),
                               int(math.floor((math.sqrt(disc) - shift_a) / d0)) + 1):
                    ea = a * d0 + shift_a
                    row = math.sqrt(max(disc - ea * ea, 0.0))
                    for b in range(int(math.ceil((-row - shift_b) / d0)),
                                   int(math.floor((row - shift_b) / d0)) + 1):
                        eb = b * d0 + shift_b
                        ox = ea * ax + eb * bx + along * nx
                        oy = ea * ay + eb * by + along * ny
                        oz = ea * az + eb * bz + along * nz
                        r2 = ox * ox + oy * oy + oz * oz
                        if r2 >= re * re:  # on the disc's rim
                            continue
                        inside, _, _, _ = surface_distance(code, parameters, wall, x + ox,
                                                           y + oy, z + oz)
                        if code[wall] == BOX:
                            inside = seen_distance(parameters, wall, inside, x, y, z, ox, oy,
                                                   oz)
                        if inside > 0.0:
                            continue
                        w = weight(math.sqrt(r2), re) * _share(
                            code, parameters, within, wall, depth, x, y, z, ox, oy, oz,
                            BLEND * d0)
                        zs += w
                        if gradient:
                            f = w / r2
                            tx, ty, tz = _orthogonal_part(ox, oy, oz, ux, uy, uz, vx, vy, vz)
                            tx, ty, tz = _orthogonal_part(tx, ty, tz, wx, wy, wz, 0.0, 0.0,
                                                          0.0)
                            px = ox - tx
                            py = oy - ty
                            pz = oz - tz
                            lift = density * (body_force[0] * px + body_force[1] * py
                                              + body_force[2] * pz)
                            pushed = f * (max(pressure_i + lift, 0.0) + shift)
                            cx += pushed * px
                            cy += pushed * py
                            cz += pushed * pz
                            t00, t01, t02, t11, t12, t22 = moment_added(
                                t00, t01, t02, t11, t12, t22, f, tx, ty, tz)
    return zs, cx, cy, cz, t00, t01, t02, t11, t12, t22


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def collision_reach(limit2, d0):
    """How near a surface a fluid particle collides with it: where a wall particle of the
    first layer, d0/2 behind the surface, would be within the collision distance."""
    return math.sqrt(limit2) - 0.5 * d0


@njit(inline="always", fastmath=FAST_MATH, cache=True)
def surface_collisions(position, velocity, code, parameters, reach, restitution, only, i):
    """Velocity change of fluid particle i from the walls whose surfaces lie nearer than
    ``reach`` (wall ``only``'s alone where it is not -1), each along its normal while i
    approaches it; and how many acted."""
    cx = cy = cz = 0.0
    collisions = 0
    for w in range(code.shape[0]):
        d, nx, ny, nz = surface_distance(code, parameters, w, position[i, 0], position[i, 1],
                                         position[i, 2])
        if d < reach and (only < 0 or w == only):
            ex, ey, ez = wall_collision_impulse(velocity[i, 0], velocity[i, 1], velocity[i, 2],
                                                nx, ny, nz, restitution)
            if ex != 0.0 or ey != 0.0 or ez != 0.0:
                collisions += 1
            cx += ex
            cy += ey
            cz += ez
    return cx, cy, cz, collisions
