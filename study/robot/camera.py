"""The robot's simulated RGB camera: a pinhole camera rendered one image column at a time.

The world is flat and every object is a vertical solid (a ball, a cylinder, four walls),
so a camera at fixed height sees it column by column: cast one ray per column in the
floor plane, intersect it with each object's footprint circle, and draw the object's
vertical extent at that distance (row = cy - f * height / depth). That gives true
perspective (objects shrink and move towards the horizon with distance), occlusion
(per column the nearer object is painted last) and a field of view (rays exist only
inside it). What it renders is a label map (which object each pixel is), so ground
truth such as "is the ball in view" comes for free; `render` colours it into the RGB
image, and the features read the labels directly (study.robot.features).

A live server renders every session's camera 30 times a second, so the geometry and
the painting are one compiled loop over the columns (study.jit) rather than some fifty
numpy calls on 80-element arrays. It is written operation for operation as the
vectorised form it replaced (the same products, sums and quotients in the same order,
numpy's rules for maximum, minimum and clip), and its cos, sin, atan2, asin and tan are
the C library's, which is what numpy's float64 functions call on x86-64 without
AVX-512 (with it, numpy may use SIMD versions of its own): on such a machine, this one
and CI's, the label maps are bit for bit those of the numpy code, so every result
computed before stands (tests/study/robot/test_camera.py renders a sweep of scenes
both ways).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from study.jit import jit

__all__ = ["CameraSpec", "Camera", "Ball", "Cylinder", "SKY", "WALL", "FLOOR", "BALL", "CYL_BODY", "CYL_TOP", "PALETTE"]

# pixel labels and their colours (RGB)
SKY, WALL, FLOOR, BALL, CYL_BODY, CYL_TOP = range(6)
PALETTE = np.array([
    [205, 210, 215],  # sky / ceiling: pale grey
    [170, 160, 140],  # walls: beige
    [95, 95, 100],    # floor: dark grey
    [255, 60, 170],   # the pink ball
    [120, 120, 130],  # the cylinder's grey body
    [230, 115, 36],   # the cylinder's orange top: (Cr, Cb) = (192, 70), the authors' camera script's target
], dtype=np.uint8)
LIMIT = float(np.radians(89.0))  # elevations are clipped to +-89 degrees before their tangent


@dataclass(frozen=True)
class CameraSpec:
    """A Kinect-like RGB camera mounted on the robot, looking straight ahead."""

    width: int = 80
    """Image columns."""
    height: int = 60
    """Image rows (4:3 like the Kinect)."""
    hfov_deg: float = 57.0
    """Horizontal field of view in degrees (the Kinect's ~57)."""
    mount_height: float = 0.30
    """Height of the lens above the floor, metres."""
    wall_height: float = 0.5
    """Height of the arena walls, metres."""


@dataclass(frozen=True)
class Ball:
    """A sphere resting on the floor."""

    x: float
    y: float
    radius: float


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder standing on the floor, grey below `top_from`, orange above."""

    x: float
    y: float
    radius: float
    height: float
    top_from: float


@jit
def _clip(v, low, high):
    """numpy's clip of a float: max(v, low) then min(., high), NaN passed through."""
    v = v if (v > low or v != v) else low
    return v if (v < high or v != v) else high


@jit
def _maximum(a, b):
    """numpy's maximum of floats (NaN wins)."""
    return a if (a >= b or a != a) else b


@jit
def _minimum(a, b):
    """numpy's minimum of floats (NaN wins)."""
    return a if (a <= b or a != a) else b


@jit
def _render(labels, rows, col_angles, cos_cols, x, y, heading, arena_half, cy, focal, wall_dz, hc, lim,
            balls, cylinders):
    """Paint `labels` (filled with SKY) as seen from (x, y, heading); balls: (n, 4) x, y, radius, radius^2;
    cylinders: (n, 6) x, y, radius, radius^2, height, top_from. See Camera.render_labels."""
    n_rows, n_cols = labels.shape
    n_balls, n_obj = balls.shape[0], balls.shape[0] + cylinders.shape[0]
    inf = math.inf
    dx, dy = np.empty(n_cols), np.empty(n_cols)
    for c in range(n_cols):
        ang = heading + col_angles[c]
        dx[c], dy[c] = math.cos(ang), math.sin(ang)

    # walls: exit distance of each ray from the square arena; span 0 the wall, span 1 the floor below it
    walls = np.empty((2, 2, n_cols))  # span, top / bottom, column
    for c in range(n_cols):
        tx = (arena_half - x) / dx[c] if dx[c] > 0 else ((-arena_half - x) / dx[c] if dx[c] < 0 else inf)
        ty = (arena_half - y) / dy[c] if dy[c] > 0 else ((-arena_half - y) / dy[c] if dy[c] < 0 else inf)
        depth = _maximum(_minimum(tx, ty), 1e-3) * cos_cols[c]
        walls[0, 0, c] = cy - focal * wall_dz / depth
        walls[0, 1, c] = walls[1, 0, c] = cy - focal * (-hc) / depth
        walls[1, 1, c] = inf

    # objects: up to two spans each (top / bottom rows; an empty span where a column misses it)
    spans = np.empty((n_obj, 2, 2, n_cols))
    span_ids = np.zeros((n_obj, 2), dtype=np.uint8)
    n_spans = np.zeros(n_obj, dtype=np.int64)
    fronts = np.full((n_obj, n_cols), inf)
    seen = np.zeros(n_obj, dtype=np.bool_)
    for i in range(n_obj):
        if i < n_balls:
            ox, oy, r2 = balls[i, 0], balls[i, 1], balls[i, 3]
        else:
            ox, oy, r2 = cylinders[i - n_balls, 0], cylinders[i - n_balls, 1], cylinders[i - n_balls, 3]
        rx, ry = ox - x, oy - y
        q = rx * rx + ry * ry
        for c in range(n_cols):
            s = rx * dx[c] + ry * dy[c]  # distance along the ray to the closest approach
            p2 = q - s * s
            if p2 < r2 and s > 0:
                seen[i] = True
        if not seen[i]:
            continue
        for c in range(n_cols):
            s = rx * dx[c] + ry * dy[c]
            p2 = q - s * s
            hit = p2 < r2 and s > 0
            cut = math.sqrt(_maximum(r2 - p2, 0.0))  # half the chord of the footprint in this column's plane
            if i < n_balls:  # a sphere: its vertical extent at the cut, seen at elevation elev +- half
                n_spans[i], span_ids[i, 0] = 1, BALL
                dz = balls[i, 2] - hc
                rng = math.sqrt(s * s + dz * dz)
                elev = math.atan2(dz, s)
                half = math.asin(_clip(cut / _maximum(rng, 1e-6), 0.0, 1.0))
                top = cy - focal * math.tan(_clip(elev + half, -lim, lim)) / cos_cols[c]
                bottom = cy - focal * math.tan(_clip(elev - half, -lim, lim)) / cos_cols[c]
                spans[i, 0, 0, c] = top if hit else inf
                spans[i, 0, 1, c] = bottom if hit else -inf
                fronts[i, c] = s - cut if hit else inf
            else:  # an upright cylinder: grey body below top_from, orange top above
                k = i - n_balls
                n_spans[i], span_ids[i, 0], span_ids[i, 1] = 2, CYL_BODY, CYL_TOP
                t = s - cut
                d = _maximum(t, 1e-3) * cos_cols[c]
                r_top = cy - focal * (cylinders[k, 4] - hc) / d
                r_mid = cy - focal * (cylinders[k, 5] - hc) / d
                r_bot = cy - focal * (0.0 - hc) / d
                spans[i, 0, 0, c], spans[i, 0, 1, c] = (r_mid, r_bot) if hit else (inf, -inf)
                spans[i, 1, 0, c], spans[i, 1, 1, c] = (r_top, r_mid) if hit else (inf, -inf)
                fronts[i, c] = t if hit else inf

    # far to near, so the nearer one overwrites (occlusion). Seen from one point, two disjoint
    # convex objects keep the same depth order in every column that hits both (a line separates
    # them), so the first column that hits every object in view decides; objects that share no
    # column can be painted in any order (each by its nearest point). Ties keep the order given.
    shared = -1
    for c in range(n_cols):
        every = True
        for i in range(n_obj):
            if seen[i] and not math.isfinite(fronts[i, c]):
                every = False
        if every:
            shared = c
            break
    order = np.empty(n_obj, dtype=np.int64)
    key = np.empty(n_obj)
    n_seen = 0
    for i in range(n_obj):
        if not seen[i]:
            continue
        if shared >= 0:
            key[i] = -fronts[i, shared]
        else:
            nearest = inf
            for c in range(n_cols):
                nearest = _minimum(nearest, fronts[i, c])
            key[i] = -nearest
        j = n_seen  # a stable insertion sort by key, ascending
        while j > 0 and key[order[j - 1]] > key[i]:
            order[j] = order[j - 1]
            j -= 1
        order[j] = i
        n_seen += 1

    _paint(labels, rows, walls[0, 0], walls[0, 1], WALL)
    _paint(labels, rows, walls[1, 0], walls[1, 1], FLOOR)
    for j in range(n_seen):
        i = order[j]
        for k in range(n_spans[i]):
            _paint(labels, rows, spans[i, k, 0], spans[i, k, 1], span_ids[i, k])


@jit
def _paint(labels, rows, top, bottom, label):
    """labels[r, c] = label where top[c] <= rows[r] < bottom[c]; rows ascend, so that is one run per column."""
    n_rows = labels.shape[0]
    for c in range(labels.shape[1]):
        r = 0
        while r < n_rows and not rows[r] >= top[c]:
            r += 1
        while r < n_rows and rows[r] < bottom[c]:
            labels[r, c] = label
            r += 1


class Camera:
    """Renders (H, W, 3) uint8 images and (H, W) label maps of a flat world."""

    def __init__(self, spec: CameraSpec = CameraSpec()):
        self.spec = spec
        w, h = spec.width, spec.height
        self.focal = (w / 2) / np.tan(np.radians(spec.hfov_deg) / 2)
        u = np.arange(w) + 0.5
        # column 0 is the left of the image, i.e. counter-clockwise of the heading
        self.col_angles = np.arctan((w / 2 - u) / self.focal)
        self.cos_cols = np.cos(self.col_angles)
        self.cy = h / 2
        self.rows = (np.arange(h) + 0.5)[:, None]  # (H, 1) pixel-centre rows

    def render_labels(self, x: float, y: float, heading: float, arena_half: float,
                      balls: tuple[Ball, ...] = (), cylinders: tuple[Cylinder, ...] = ()) -> np.ndarray:
        """Label map seen from a camera at (x, y) facing `heading` (radians, ccw from +x): a new array each call."""
        spec = self.spec
        labels = np.full((spec.height, spec.width), SKY, dtype=np.uint8)
        ball_rows = np.array([(b.x, b.y, b.radius, b.radius ** 2) for b in balls], dtype=float).reshape(-1, 4)
        cylinder_rows = np.array([(c.x, c.y, c.radius, c.radius ** 2, c.height, c.top_from) for c in cylinders],
                                 dtype=float).reshape(-1, 6)
        _render(labels, self.rows[:, 0], self.col_angles, self.cos_cols, float(x), float(y), float(heading),
                float(arena_half), float(self.cy), float(self.focal), spec.wall_height - spec.mount_height,
                spec.mount_height, LIMIT, ball_rows, cylinder_rows)
        return labels

    def render(self, labels: np.ndarray) -> np.ndarray:
        """RGB image (H, W, 3) uint8 from a label map (`take`: PALETTE[labels], without fancy indexing's overhead)."""
        return PALETTE.take(labels, axis=0)
