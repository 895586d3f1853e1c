"""The paper's camera features, one function per stage (Robotics Case Study):

    colour channels -> 8x8 sum pooling -> T_i(x) = min(x / phi_i, 1) for three phi_i -> 2x8 max pool, stride 1

* Colour channels: how ball-pink and how cylinder-orange each pixel is, 1 at the target
  colour falling to 0 at `COLOUR_RADIUS` RGB units away (the authors' driver also scores
  colour distance and zeroes weak responses; this is the same idea without OpenCV).
* Sum pooling to an 8x8 grid, divided by each cell's pixel count, so a cell reads as the
  fraction of it covered by the colour (80x60 does not split evenly into 8 rows, so
  cells are 10 x 7-8 pixels; dividing by area keeps every cell on the same 0..1 scale).
* Three saturating units per cell. phi (near, middle, far) = (1.0, 0.25, 0.02) of a cell:
  the far unit fires on any sighting (~1.5 px), the middle one saturates once the object
  fills a quarter of a cell (the 20 cm ball at about 2.5 m), the near one only when the
  object fills whole cells (the ball within about 1 m, and then across more columns the
  closer it is). The authors' robot used the same near/middle/far layering with ramps
  of (0.10-0.15, 0.01-0.03, 0.0015-0.003) for the ball; our ball and camera differ, so
  phi was set from our own geometry (docs/robot.md, "The scene, the camera, the features").
* Max pooling with a window 2 columns wide and all 8 rows tall, stride 1: 7 outputs per
  map. We read "2x8" as width x height: it discards height (the image row mostly says
  distance, which the units already encode) but keeps left-right position, which
  turning towards or away from an object needs. `ROW_WISE` pooling is the other reading.

Output: 2 colours x 3 units x 7 windows = 42 numbers in [0, 1], colour-major.

The simulated camera paints every pixel in one of a few palette colours, so the robot
reads its features off the label map (`features_of_labels`): each label's colour
channels are computed once (`colour_table`) and looked up per pixel, instead of
converting and measuring 4800 RGB pixels 30 times a second. The numbers are the same
bits as `features(palette[labels])`: a pixel's channel value depends on its colour
alone (the squared distance of integer RGB differences is an exact integer in float32,
and each later operation rounds once, pixel by pixel), and the pooling stages get the
same array. For the camera's own palette every channel value is 0 or 1 (each colour is
a target or far from both), so a cell's sum is a count of pixels, exact in any order:
then one compiled pass counts them and runs the later stages, each operation as numpy
does it; a palette with values in between goes through the numpy stages.
"""

from __future__ import annotations

import functools

import numpy as np

from study.jit import jit

__all__ = ["BALL_RGB", "CYLINDER_RGB", "COLOUR_RADIUS", "PHI", "GRID", "N_FEATURES",
           "colour_channels", "colour_table", "lookup", "sum_pool", "threshold_units", "max_pool", "features",
           "features_of_labels"]

BALL_RGB = (255, 60, 170)
CYLINDER_RGB = (230, 115, 36)
COLOUR_RADIUS = 90.0
PHI = (1.0, 0.25, 0.02)
GRID = 8
POOL = 2
N_FEATURES = 2 * len(PHI) * (GRID - POOL + 1)


def colour_channels(image: np.ndarray, targets=(BALL_RGB, CYLINDER_RGB), radius: float = COLOUR_RADIUS) -> np.ndarray:
    """(H, W, 3) uint8 -> (C, H, W) float in [0, 1]: 1 - distance to the target colour / radius, clipped."""
    img = image.astype(np.float32)
    out = np.empty((len(targets),) + image.shape[:2], dtype=np.float32)
    for k, target in enumerate(targets):
        diff = img - np.asarray(target, dtype=np.float32)
        dist = np.sqrt(np.einsum("hwc,hwc->hw", diff, diff))
        out[k] = np.clip(1.0 - dist / radius, 0.0, 1.0)
    return out


@functools.lru_cache(maxsize=8)
def _colour_table(palette: bytes, targets: tuple, radius: float) -> tuple[np.ndarray, bool]:
    """The table, and whether all its values are 0 or 1."""
    colours = np.frombuffer(palette, dtype=np.uint8).reshape(1, -1, 3)
    table = colour_channels(colours, targets, radius)[:, 0]
    table.flags.writeable = False
    return table, bool(np.isin(table, (0.0, 1.0)).all())


def _table_of(palette: np.ndarray, targets=(BALL_RGB, CYLINDER_RGB), radius: float = COLOUR_RADIUS):
    palette = np.ascontiguousarray(palette, dtype=np.uint8)
    return _colour_table(palette.tobytes(), tuple(tuple(t) for t in targets), float(radius))


def colour_table(palette: np.ndarray, targets=(BALL_RGB, CYLINDER_RGB), radius: float = COLOUR_RADIUS) -> np.ndarray:
    """(n_labels, 3) uint8 palette -> (C, n_labels) float32: `colour_channels` of each label's colour (cached, read-only)."""
    return _table_of(palette, targets, radius)[0]


@jit
def _lookup(table, labels, out):
    for k in range(table.shape[0]):
        for r in range(labels.shape[0]):
            for c in range(labels.shape[1]):
                out[k, r, c] = table[k, labels[r, c]]


def lookup(table: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """(C, n_labels) table, (H, W) integer labels -> (C, H, W): table[:, labels], C-contiguous
    (compiled, so the labels are not checked: they must index the table, as a camera's do)."""
    out = np.empty((table.shape[0],) + labels.shape, dtype=table.dtype)
    _lookup(table, labels, out)
    return out


@functools.lru_cache(maxsize=8)
def _cells(h: int, w: int, grid: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each cell's first row and first column, and its pixel count."""
    re, ce = (np.arange(grid) * h) // grid, (np.arange(grid) * w) // grid
    area = np.diff(np.append(re, h))[:, None] * np.diff(np.append(ce, w))[None, :]
    for a in (re, ce, area):
        a.flags.writeable = False
    return re, ce, area


def sum_pool(channels: np.ndarray, grid: int = GRID) -> np.ndarray:
    """(C, H, W) -> (C, grid, grid): sum over each cell divided by the cell's pixel count."""
    _, h, w = channels.shape
    re, ce, area = _cells(h, w, grid)
    sums = np.add.reduceat(np.add.reduceat(channels, re, axis=1), ce, axis=2)
    return sums / area


def threshold_units(cells: np.ndarray, phi=PHI) -> np.ndarray:
    """(C, G, G) -> (C, len(phi), G, G): T_i(x) = min(x / phi_i, 1)."""
    phi = np.asarray(phi, dtype=np.float32).reshape(1, -1, 1, 1)
    return np.minimum(cells[:, None] / phi, 1.0)


def max_pool(units: np.ndarray, width: int = POOL, row_wise: bool = False) -> np.ndarray:
    """(..., G, G) -> (..., G - width + 1): max over windows `width` columns wide, all rows tall.

    row_wise=True reads the window the other way (all columns wide, `width` rows tall).
    """
    if row_wise:
        units = np.swapaxes(units, -1, -2)
    cols = units.max(axis=-2)  # all rows of each column
    n = cols.shape[-1] - width + 1
    out = cols[..., :n]
    for k in range(1, width):
        out = np.maximum(out, cols[..., k:k + n])
    return out


@functools.lru_cache(maxsize=8)
def _cell_of(h: int, w: int, grid: int) -> tuple[np.ndarray, np.ndarray]:
    """The grid cell of each row and of each column (sum_pool's cells)."""
    re, ce, _ = _cells(h, w, grid)
    rows, cols = np.searchsorted(re, np.arange(h), side="right") - 1, np.searchsorted(ce, np.arange(w), side="right") - 1
    return rows, cols


@jit
def _counted(labels, table, row_cell, col_cell, area, phi, width, row_wise):
    """_pool(lookup(table, labels)) for a table of zeros and ones: sums are pixel counts, then
    threshold_units and max_pool operation for operation (see the module docstring)."""
    n_colours, grid = table.shape[0], area.shape[0]
    counts = np.zeros((n_colours, grid, grid))
    for r in range(labels.shape[0]):
        for c in range(labels.shape[1]):
            for k in range(n_colours):
                if table[k, labels[r, c]] != 0.0:
                    counts[k, row_cell[r], col_cell[c]] += 1.0
    n_phi, n_win = phi.shape[0], grid - width + 1
    out = np.empty(n_colours * n_phi * n_win, dtype=np.float32)
    lines = np.empty(grid)
    for k in range(n_colours):
        for p in range(n_phi):
            for j in range(grid):  # each column's maximum over the rows (each row's, row-wise)
                best = -np.inf
                for i in range(grid):
                    a, b = (j, i) if row_wise else (i, j)
                    unit = counts[k, a, b] / area[a, b] / phi[p]
                    unit = unit if unit <= 1.0 else 1.0
                    best = unit if unit > best else best
                lines[j] = best
            for w in range(n_win):
                m = lines[w]
                for d in range(1, width):
                    m = lines[w + d] if lines[w + d] > m else m
                out[(k * n_phi + p) * n_win + w] = np.float32(m)
    return out


def _pool(channels: np.ndarray, phi, row_wise: bool) -> np.ndarray:
    pooled = max_pool(threshold_units(sum_pool(channels), phi), row_wise=row_wise)
    return pooled.reshape(-1).astype(np.float32)


def features(image: np.ndarray, phi=PHI, row_wise: bool = False) -> np.ndarray:
    """The whole pipeline: (H, W, 3) uint8 image -> flat float32 vector of N_FEATURES."""
    return _pool(colour_channels(image), phi, row_wise)


def features_of_labels(labels: np.ndarray, palette: np.ndarray, phi=PHI, row_wise: bool = False) -> np.ndarray:
    """`features(palette[labels])` from an (H, W) label map and its (n_labels, 3) palette (see the module docstring)."""
    table, binary = _table_of(palette)
    h, w = labels.shape
    if not binary or h < GRID or w < GRID:
        return _pool(lookup(table, labels), phi, row_wise)
    rows, cols = _cell_of(h, w, GRID)
    phi64 = np.asarray(phi, dtype=np.float32).astype(np.float64)  # threshold_units divides by float32 phi
    return _counted(labels, table, rows, cols, _cells(h, w, GRID)[2], phi64, POOL, row_wise)
