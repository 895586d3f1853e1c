"""The authors' camera features: what their robot's learner saw, as their code computes it.

Not the paper's text (that is study.robot.features) but its public code: the camera script
`scripts/burlap_multi_color_features_dimage.py` (repository jmacglashan/turtlebot) and
the tile coder `TileCodedVision` (jmacglashan/feedback_advantage), built with receptive
width 3 in `TurtlebotDiscreteTrain`. The stages, each a function here:

1. Distance image per colour (the script's `distImage`): the RGB image in YCrCb (OpenCV's
   formula), luma masked out (its `tMasks` [1, 0, 0]), the distance d of (Cr, Cb) to the
   target colour, value 255 (1 - d / 255)^2 as uint8, then zeroed unless above the
   colour's threshold (`cv2.THRESH_TOZERO`).
2. Depth scales (its `computeWindowResponse`): per cell of an 8x8 grid the mean value /
   255 (`numOn`), and per scale (near, middle, far) a ramp from `response` to `cap`:
   255 (numOn - response) / (cap - response), truncated to an integer, clipped to 0..255.
   A scale is "active" in a cell as soon as the value is above 0, i.e. above the ramp's
   lower cut-off, not at saturation.
3. Tiles (TileCodedVision): per colour only the first active scale in the order near,
   middle, far counts. Its 8 columns (all rows summed) are grouped three columns wide
   at three offsets (-2, -1, 0; group = (column - offset) // 3, four groups per offset),
   and in each of the three tilings the heaviest group is on: three binary features per
   visible colour, 2 colours x 3 scales x 3 tilings x 4 groups = 72 in all (the
   learner adds the tanh bias per action). Two quirks are kept: the code normalises the
   first three groups by their sum but not the fourth, which at offset -2 holds column 7
   alone, so that group wins as soon as the object touches the rightmost column (its raw
   sum of values 1..255 is at least 1, a normalised share at most 1), unless one group
   holds all the rest; and the first of equal groups wins.
   The fourth group at offsets -1 and 0 is always empty: 60 of the 72 can ever be on.

Constants and their sources:
- BALL_TARGET, CYLINDER_TARGET, THRESHOLDS, RAMPS: the script's defaults (its
  `tColors`, `thresholds`, `response_nears` / `_mids` / `_fars`; all ROS parameters,
  calibrated to their objects and camera). Our pink ball (study.robot.camera.PALETTE)
  scores 144 of 255 against their ball target; our cylinder top is painted in the orange
  their cylinder target names (our first orange scored 199, one below the threshold 200).
- BALL_RAMP_SCALE: ours, the one constant not from their code. Their ball's ramps begin
  at a tenth of a cell (near) and a hundredth (middle): set for a ball that is small in
  their image. Our 20 cm ball still covers more than that of a cell 3.5 m away, so their
  near scale would be on across the whole arena and the features would not tell near
  from far. The ball's three ramps are multiplied by this factor so that its near scale
  begins where the ball fills 95 % of a cell (0.95 x 144 / 255 = 0.536 = 0.1 x 5.36),
  which is where the paper reading's near unit saturates (phi = 1 cell, study.robot.features).
  Dead ahead the near scale comes on within about 0.75 m; at other bearings it may be on
  from 1.0-1.4 m, as the ball happens to sit on the cell grid. How the factor was
  chosen, and the ceilings at other factors: docs/notebook/robot.md.
- GRID 8 (the script's `factor`), WIDTH 3 (`new TileCodedVision(3)`), OFFSETS
  (-width + i + 1 for i < width), GROUPS ceil(8 / 3) + 1 = 4 (`nCols`).

As with the paper's features, the robot reads these off its camera's label map
(`features_of_labels`): stage 1 is a function of a pixel's colour alone (integer
results), so it is computed once per palette colour and looked up per pixel, which
gives the same distance images as `features(palette[labels])` without converting 4800
pixels to YCrCb every decision.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from study.robot.features import lookup, sum_pool

__all__ = ["BALL_TARGET", "CYLINDER_TARGET", "THRESHOLDS", "RAMPS", "BALL_RAMP_SCALE", "GRID", "WIDTH",
           "OFFSETS", "GROUPS", "N_TILE_FEATURES", "ycrcb", "distance_image", "depth_scales", "tiles", "features",
           "features_of_labels"]

BALL_TARGET = (255, 200)       # (Cr, Cb) of tColors[0] = [107, 255, 200]; Y is masked
CYLINDER_TARGET = (192, 70)    # tColors[1] = [200, 192, 70]
THRESHOLDS = (80, 200)
RAMPS = (((0.1, 0.15), (0.01, 0.03), (0.0015, 0.003)),   # ball: near, middle, far (response, cap)
         ((0.65, 0.8), (0.1, 0.2), (0.0015, 0.003)))     # cylinder
BALL_RAMP_SCALE = 0.95 * 144 / 255 / 0.1
GRID = 8
WIDTH = 3
OFFSETS = tuple(-WIDTH + i + 1 for i in range(WIDTH))
GROUPS = math.ceil(GRID / WIDTH) + 1
N_SCALES = 3
N_TILE_FEATURES = 2 * N_SCALES * WIDTH * GROUPS
# column -> group for each offset; Java's int division truncates, and column - offset >= 0 here
_GROUP_OF = np.array([[(j - off) // WIDTH for j in range(GRID)] for off in OFFSETS])


def ycrcb(image: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (H, W, 3) YCrCb as OpenCV's 8-bit conversion computes it (rounded)."""
    r, g, b = (image[..., k].astype(np.float64) for k in range(3))
    y = 0.299 * r + 0.587 * g + 0.114 * b
    return np.clip(np.rint(np.stack([y, (r - y) * 0.713 + 128.0, (b - y) * 0.564 + 128.0], axis=-1)), 0, 255)


@functools.lru_cache(maxsize=8)
def _distance_table(target: tuple[int, int], threshold: int) -> np.ndarray:
    """(256, 256) uint8 over every (Cr, Cb): the script's thresholded distance value (exact: Cr, Cb are integers)."""
    cr, cb = np.meshgrid(np.arange(256.0), np.arange(256.0), indexing="ij")
    d = np.hypot(cr - target[0], cb - target[1])
    value = np.clip(255.0 * (1.0 - d / 255.0) ** 2, 0, 255).astype(np.uint8)
    return np.where(value > threshold, value, 0).astype(np.uint8)


def distance_image(ycc: np.ndarray, target: tuple[int, int], threshold: int) -> np.ndarray:
    """(H, W, 3) YCrCb -> (H, W) uint8: 255 (1 - |(Cr, Cb) - target| / 255)^2, zero unless above `threshold`."""
    c = ycc.astype(np.intp)
    return _distance_table(tuple(target), int(threshold))[c[..., 1], c[..., 2]]


def depth_scales(dimage: np.ndarray, ramps, scale: float = 1.0) -> np.ndarray:
    """(H, W) distance image -> (3, 8, 8) values 0..255: each cell's mean / 255 through each scale's ramp."""
    return _ramps(dimage[None].astype(np.float64) / 255.0, ramps, scale)


def _ramps(fraction: np.ndarray, ramps, scale: float) -> np.ndarray:
    """(1, H, W) distance image / 255 -> depth_scales."""
    num_on = sum_pool(fraction, GRID)[0]
    out = np.empty((len(ramps), GRID, GRID))
    for i, (response, cap) in enumerate(ramps):
        lo, hi = response * scale, cap * scale
        out[i] = np.clip(np.trunc((num_on - lo) / (hi - lo) * 255.0), 0, 255)
    return out


def tiles(scales: np.ndarray) -> list[int]:
    """Active tiles of one colour (indices in 0..35): the first active scale's heaviest group per tiling."""
    for s, cells in enumerate(scales):
        if not (cells > 0).any():
            continue
        columns = cells.sum(axis=0)
        on = []
        for t, group_of in enumerate(_GROUP_OF):
            groups = np.bincount(group_of, weights=columns, minlength=GROUPS)
            share = groups[:3].sum()
            if share > 0:
                groups[:3] /= share  # the code normalises the first three groups only
                best = int(np.argmax(groups))  # the first of equal groups
            else:
                best = 3  # 0 / 0 is NaN in Java, and NaN is never the maximum
            on.append(s * WIDTH * GROUPS + t * GROUPS + best)
        return on
    return []


COLOURS = ((BALL_TARGET, THRESHOLDS[0], RAMPS[0], BALL_RAMP_SCALE), (CYLINDER_TARGET, THRESHOLDS[1], RAMPS[1], 1.0))


def _vector(per_colour_tiles) -> np.ndarray:
    x = np.zeros(N_TILE_FEATURES, dtype=np.float32)
    per_colour = N_TILE_FEATURES // 2
    for k, on in enumerate(per_colour_tiles):
        x[[k * per_colour + i for i in on]] = 1.0
    return x


def features(image: np.ndarray) -> np.ndarray:
    """The whole pipeline: (H, W, 3) uint8 image -> flat float32 0/1 vector of N_TILE_FEATURES, colour-major."""
    ycc = ycrcb(image)
    return _vector(tiles(depth_scales(distance_image(ycc, target, threshold), ramps, scale))
                   for target, threshold, ramps, scale in COLOURS)


@functools.lru_cache(maxsize=8)
def _fraction_table(palette: bytes) -> np.ndarray:
    """(colours, n_labels) float64: each palette colour's distance image value / 255, per target colour."""
    ycc = ycrcb(np.frombuffer(palette, dtype=np.uint8).reshape(1, -1, 3))
    table = np.stack([distance_image(ycc, target, threshold)[0].astype(np.float64) / 255.0
                      for target, threshold, _, _ in COLOURS])
    table.flags.writeable = False
    return table


def features_of_labels(labels: np.ndarray, palette: np.ndarray) -> np.ndarray:
    """`features(palette[labels])` from an (H, W) label map and its (n_labels, 3) palette (see the module docstring)."""
    table = _fraction_table(np.ascontiguousarray(palette, dtype=np.uint8).tobytes())
    fractions = lookup(table, labels)
    return _vector(tiles(_ramps(fractions[k:k + 1], ramps, scale)) for k, (_, _, ramps, scale) in enumerate(COLOURS))
