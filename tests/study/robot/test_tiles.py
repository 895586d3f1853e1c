"""The authors' tile features, stage by stage, on constructed images and rendered scenes.

Expected values are read off the authors' code by hand (the camera script's formulas,
TileCodedVision's column groups), not computed with the functions under test.
"""

import math

import numpy as np

from study.robot import tiles as T
from study.robot.camera import (
    BALL,
    CYL_BODY,
    CYL_TOP,
    FLOOR,
    PALETTE,
    SKY,
    WALL,
    Ball,
    Camera,
    Cylinder,
)

# Which group is on, per offset, for an object in one image column alone (TileCodedVision:
# group = (column - offset) / 3 in Java's integer division): offset -2 groups {0} {1,2,3} {4,5,6} {7},
# offset -1 {0,1} {2,3,4} {5,6,7}, offset 0 {0,1,2} {3,4,5} {6,7}.
GROUP_OF_COLUMN = {-2: [0, 1, 1, 1, 2, 2, 2, 3], -1: [0, 0, 1, 1, 1, 2, 2, 2], 0: [0, 0, 0, 1, 1, 1, 2, 2]}
SCALE = {"near": 0, "middle": 1, "far": 2}


def named(indices):
    """Tile indices of one colour (0..35: scale x 12 + offset x 4 + group) as {(scale, offset, group)}."""
    names = {v: k for k, v in SCALE.items()}
    return {(names[i // 12], (-2, -1, 0)[i % 12 // 4], i % 4) for i in indices}


def on(x, colour=0):
    """The active tiles of one colour in a feature vector."""
    return named(np.flatnonzero(x[colour * 36:(colour + 1) * 36]))


def scene(ball=None, cyl=None):
    """The robot at the origin facing +x; ball / cylinder at (distance, bearing), bearing + = left."""
    cam = Camera()
    place = lambda d, b: (d * math.cos(b), d * math.sin(b))  # noqa: E731
    balls = (Ball(*place(*ball), 0.1),) if ball else ()
    cyls = (Cylinder(*place(*cyl), 0.12, 0.5, 0.4),) if cyl else ()
    return cam.render(cam.render_labels(0.0, 0.0, 0.0, 2.0, balls, cyls))


def test_distance_image_keeps_our_pink_and_orange_and_drops_everything_else():
    img = PALETTE[np.array([[BALL, CYL_TOP, CYL_BODY, SKY, WALL, FLOOR]], np.uint8)]
    ycc = T.ycrcb(img)
    ball = T.distance_image(ycc, T.BALL_TARGET, T.THRESHOLDS[0])[0]
    cyl = T.distance_image(ycc, T.CYLINDER_TARGET, T.THRESHOLDS[1])[0]
    # pink (255, 60, 170): (Cr, Cb) = (217, 150), 63 from (255, 200): 255 (1 - 63 / 255)^2 = 144 > 80
    assert ball.tolist() == [144, 0, 0, 0, 0, 0]
    # the orange top (230, 115, 36): (192, 69), 1 from (192, 70): 253 > 200
    assert cyl.tolist() == [0, 253, 0, 0, 0, 0]


def test_depth_scales_are_the_scripts_ramps_truncated_and_clipped():
    dimage = np.zeros((60, 80), np.uint8)
    dimage[0:7, 0:10][:1, :7] = 255            # cell (0, 0) is 70 pixels: 7 on, numOn = 0.1
    dimage[0:7, 10:20][:2, :7] = 255           # cell (0, 1): 14 on, numOn = 0.2
    dimage[0:7, 20:30][:1, :1] = 255           # cell (0, 2): 1 on, numOn = 1 / 70
    s = T.depth_scales(dimage, T.RAMPS[0])      # the ball's ramps as the script has them
    # near (0.1, 0.15): 0.1 -> 0, 0.2 -> 255 (clipped), 1/70 -> below 0, clipped to 0
    assert s[SCALE["near"], 0, :3].tolist() == [0, 255, 0]
    # middle (0.01, 0.03): (1/70 - 0.01) / 0.02 * 255 = 54.6, truncated to 54
    assert s[SCALE["middle"], 0, :3].tolist() == [255, 255, 54]
    assert s[SCALE["far"], 0, :3].tolist() == [255, 255, 255]
    assert not s[:, 1:].any() and not s[:, :, 3:].any()


def test_each_column_switches_on_one_group_per_offset():
    for column in range(8):
        scales = np.zeros((3, 8, 8))
        scales[SCALE["middle"], 4, column] = 255
        want = {("middle", off, GROUP_OF_COLUMN[off][column]) for off in (-2, -1, 0)}
        assert named(T.tiles(scales)) == want, column


def test_the_nearest_active_scale_alone_counts_and_the_heaviest_group_wins():
    scales = np.zeros((3, 8, 8))
    scales[SCALE["far"], :, 0] = 255           # far scale: column 0
    scales[SCALE["middle"], 2, 1] = 10         # middle scale: a little in column 1, a lot in column 5
    scales[SCALE["middle"], 2:6, 5] = 255
    assert named(T.tiles(scales)) == {("middle", -2, 2), ("middle", -1, 2), ("middle", 0, 1)}


def test_the_rightmost_column_wins_offset_minus_two_however_faint():
    """The code normalises groups 0-2 by their sum (a share, at most 1) but not group 3 (column 7 alone at
    offset -2, a raw sum of values 1..255): a faint touch of column 7 beats most of the object."""
    scales = np.zeros((3, 8, 8))
    scales[SCALE["near"], :, 3:7] = 255        # most of the object in columns 3-6 (groups 1 and 2 at offset -2)
    scales[SCALE["near"], 3, 7] = 1            # one faint cell in column 7
    assert named(T.tiles(scales)) == {("near", -2, 3), ("near", -1, 2), ("near", 0, 1)}
    scales[SCALE["near"], :, 3] = 0            # all the rest in group 2: a share of exactly 1 ties, the first wins
    assert ("near", -2, 2) in named(T.tiles(scales))


def test_ball_dead_ahead_and_near_lights_the_near_scale_in_the_middle():
    x = T.features(scene(ball=(0.5, 0.0)))
    got = on(x)
    assert len(got) == 3 and {s for s, _, _ in got} == {"near"}
    groups = {off: g for _, off, g in got}
    # columns 2-5, symmetric about the image centre: groups {2,3,4} and {3,4,5}; at -2 one of the two middle ones
    assert groups[-1] == 1 and groups[0] == 1 and groups[-2] in (1, 2)
    assert not on(x, colour=1)


def test_ball_left_and_far_lights_the_middle_scale_on_the_left():
    got = on(T.features(scene(ball=(2.5, 0.33))))  # about 13 px from the left edge: image column 1
    assert got == {("middle", -2, 1), ("middle", -1, 0), ("middle", 0, 0)}


def test_ball_at_the_right_edge_takes_the_lone_last_group():
    got = on(T.features(scene(ball=(1.5, -0.45))))
    assert ("far", -2, 3) in got or ("middle", -2, 3) in got or ("near", -2, 3) in got
    assert {g for _, off, g in got if off != -2} == {2}


def test_near_and_far_share_no_features():
    near, far = T.features(scene(ball=(0.5, 0.0))), T.features(scene(ball=(3.0, 0.0)))
    assert near.sum() == far.sum() == 3 and not (near * far).any()


def test_the_cylinder_has_its_own_tiles_and_both_objects_light_six():
    cyl = T.features(scene(cyl=(0.6, 0.0)))
    assert not on(cyl) and {s for s, _, _ in on(cyl, colour=1)} == {"near"}
    both = T.features(scene(ball=(1.0, 0.3), cyl=(1.5, -0.3)))
    assert both.shape == (T.N_TILE_FEATURES,) == (72,) and both.sum() == 6
    assert T.features(scene()).sum() == 0


def test_the_tiles_of_the_label_map_are_those_of_its_image():
    cam, rng = Camera(), np.random.default_rng(12)
    lit = 0
    for _ in range(150):
        heading = rng.uniform(-3.2, 3.2)
        balls = (Ball(*rng.uniform(-1.9, 1.9, 2), 0.1),) if rng.random() < 0.9 else ()
        cyls = (Cylinder(*rng.uniform(-1.9, 1.9, 2), 0.12, 0.5, 0.4),) if rng.random() < 0.8 else ()
        lab = cam.render_labels(*rng.uniform(-1.5, 1.5, 2), heading, 2.0, balls, cyls)
        x = T.features_of_labels(lab, PALETTE)
        assert np.array_equal(x, T.features(cam.render(lab)))
        lit += int(x.sum() > 0)
    assert lit > 30
