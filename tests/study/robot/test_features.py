"""Each stage of the paper's feature pipeline, on constructed images and scenes."""

import numpy as np

from study.robot import features as F
from study.robot.camera import PALETTE, Ball, Camera, CameraSpec, Cylinder


def scene(ball=None, cyl=None):
    cam = Camera(CameraSpec())
    balls = (Ball(*ball, 0.1),) if ball else ()
    cyls = (Cylinder(*cyl, 0.12, 0.5, 0.4),) if cyl else ()
    return cam.render(cam.render_labels(0.0, 0.0, 0.0, 2.0, balls, cyls))


def units(img):
    """(colour, unit, window) after the max pool."""
    return F.features(img).reshape(2, 3, 7)


def test_colour_channels_pick_pink_and_orange():
    img = np.zeros((2, 2, 3), np.uint8)
    img[0, 0] = F.BALL_RGB
    img[0, 1] = F.CYLINDER_RGB
    img[1, 0] = (90, 90, 90)
    ch = F.colour_channels(img)
    assert ch.shape == (2, 2, 2)
    assert ch[0, 0, 0] == 1.0 and ch[1, 0, 1] == 1.0
    assert ch[0, 0, 1] == 0.0 and ch[1, 0, 0] == 0.0  # pink is not orange and back
    assert ch[:, 1, 0].max() == 0.0


def test_sum_pool_gives_the_covered_fraction_per_cell():
    ch = np.zeros((1, 60, 80), np.float32)
    ch[0, :7, :10] = 1.0       # exactly the first cell (60 rows split 7/8/7/8...: rows 0-6, cols 0-9)
    ch[0, 52:, 75:] = 1.0      # half of the last cell (rows 52-59, cols 70-79)
    cells = F.sum_pool(ch)
    assert cells.shape == (1, 8, 8)
    assert cells[0, 0, 0] == 1.0
    assert abs(cells[0, 7, 7] - 0.5) < 1e-6
    assert cells.sum() == 1.5


def test_threshold_units_saturate_at_phi():
    cells = np.array([[[0.0, 0.01, 0.125, 0.5, 1.0]]])
    t = F.threshold_units(cells, phi=(1.0, 0.25, 0.02))
    np.testing.assert_allclose(t[0, :, 0], [[0, 0.01, 0.125, 0.5, 1.0], [0, 0.04, 0.5, 1, 1], [0, 0.5, 1, 1, 1]])


def test_max_pool_is_two_columns_wide_all_rows_tall():
    u = np.zeros((8, 8))
    u[5, 3] = 0.7
    out = F.max_pool(u)
    assert out.shape == (7,)
    np.testing.assert_allclose(out, [0, 0, 0.7, 0.7, 0, 0, 0])  # windows 2 and 3 contain column 3
    assert F.max_pool(u, row_wise=True).tolist() == [0, 0, 0, 0, 0.7, 0.7, 0]  # the other reading keeps rows


def test_ball_dead_ahead_and_near_saturates_the_near_unit_of_the_centre_columns():
    f = units(scene(ball=(0.6, 0.0)))
    assert (f[0, 0, 2:5] == 1.0).all()     # ball colour, near unit, centre windows
    assert f[0, 0, 0] < 1.0 and f[0, 0, 6] < 1.0
    assert f[1].max() == 0.0               # no cylinder colour


def test_far_ball_lights_only_the_far_unit():
    f = units(scene(ball=(3.5, 0.0)))
    assert f[0, 2].max() == 1.0            # far unit: any sighting
    assert f[0, 0].max() < 0.5             # near unit: not close
    assert f[0, 0].max() < f[0, 1].max()   # middle unit in between


def test_feature_length_and_range_for_both_objects():
    x = F.features(scene(ball=(1.0, 0.3), cyl=(1.8, -0.4)))
    assert x.shape == (F.N_FEATURES,) == (42,)
    assert x.min() >= 0.0 and x.max() <= 1.0
    f = x.reshape(2, 3, 7)
    assert f[0, 2, :3].max() == 1.0 and f[1, 2, 4:].max() == 1.0  # ball left, cylinder right


def test_the_features_of_the_label_map_are_those_of_its_image_bit_for_bit():
    cam, rng = Camera(CameraSpec()), np.random.default_rng(11)
    for _ in range(150):
        heading = rng.uniform(-3.2, 3.2)
        balls = (Ball(*rng.uniform(-1.9, 1.9, 2), 0.1),) if rng.random() < 0.9 else ()
        cyls = (Cylinder(*rng.uniform(-1.9, 1.9, 2), 0.12, 0.5, 0.4),) if rng.random() < 0.8 else ()
        lab = cam.render_labels(*rng.uniform(-1.5, 1.5, 2), heading, 2.0, balls, cyls)
        for row_wise in (False, True):
            got = F.features_of_labels(lab, PALETTE, row_wise=row_wise)
            assert np.array_equal(got.view(np.uint32), F.features(PALETTE[lab], row_wise=row_wise).view(np.uint32))
    assert (F.colour_table(PALETTE)[:, 3] == (1.0, 0.0)).all()  # the pink ball: fully ball-pink, not orange


def test_a_palette_with_shades_between_gives_the_image_s_features_too():
    palette = np.vstack([PALETTE, [(235, 80, 160), (210, 120, 60)]]).astype(np.uint8)  # a paler pink, a duller orange
    assert 0.0 < F.colour_table(palette)[0, 6] < 1.0 and 0.0 < F.colour_table(palette)[1, 7] < 1.0
    rng = np.random.default_rng(13)
    for _ in range(20):
        lab = rng.integers(0, len(palette), (60, 80)).astype(np.uint8)
        lab[rng.random((60, 80)) < 0.6] = 0  # mostly sky, so the cells differ
        assert np.array_equal(F.features_of_labels(lab, palette).view(np.uint32), F.features(palette[lab]).view(np.uint32))
