"""The column camera on constructed scenes: perspective, field of view, occlusion."""

import numpy as np

from study.envs.camera import BALL, CYL_BODY, CYL_TOP, FLOOR, SKY, WALL, Ball, Camera, CameraSpec, Cylinder

CAM = Camera(CameraSpec())


def labels(ball=None, cyl=None, heading=0.0):
    balls = (Ball(*ball, 0.1),) if ball else ()
    cyls = (Cylinder(*cyl, 0.12, 0.5, 0.4),) if cyl else ()
    return CAM.render_labels(0.0, 0.0, heading, 2.0, balls, cyls)


def extent(lab, label):
    rows, cols = np.nonzero(lab == label)
    return rows.min(), rows.max(), cols.min(), cols.max(), len(rows)


def test_empty_scene_has_sky_wall_floor_in_that_order():
    lab = labels()
    col = lab[:, 40]
    assert col[0] == SKY and col[-1] == FLOOR
    assert WALL in col
    assert set(lab.ravel()) <= {SKY, WALL, FLOOR}


def test_ball_dead_ahead_is_centred_and_below_the_horizon():
    lab = labels(ball=(1.0, 0.0))
    r0, r1, c0, c1, _ = extent(lab, BALL)
    assert abs((c0 + c1) / 2 - 39.5) <= 1  # centred left-right
    assert r0 > 30  # a ball on the floor sits below the horizon (camera at 0.3 m)


def test_farther_is_smaller_and_nearer_the_horizon():
    near = extent(labels(ball=(0.8, 0.0)), BALL)
    far = extent(labels(ball=(2.0, 0.0)), BALL)
    assert far[4] < near[4] / 4  # area shrinks roughly with distance squared
    assert far[1] < near[1]      # its bottom edge rises towards the horizon
    # the pinhole width: 2 r f / d pixels
    width_far = far[3] - far[2] + 1
    assert abs(width_far - 2 * 0.1 * CAM.focal / 2.0) <= 1.5


def test_left_objects_appear_on_the_left_of_the_image():
    lab = labels(ball=(1.0, 0.3))
    assert extent(lab, BALL)[3] < 40


def test_object_behind_or_outside_the_field_of_view_is_invisible():
    assert not (labels(ball=(-1.0, 0.0)) == BALL).any()
    assert not (labels(ball=(0.5, 1.0)) == BALL).any()  # 63 degrees to the left, FOV is +-28.5


def test_nearer_object_occludes_the_farther_one():
    alone = (labels(cyl=(2.0, 0.0)) == CYL_BODY).sum()
    behind_ball = (labels(ball=(1.0, 0.0), cyl=(2.0, 0.0)) == CYL_BODY).sum()
    assert behind_ball < alone
    # and the other way round: a ball behind the cylinder is hidden by it
    assert not (labels(ball=(2.0, 0.0), cyl=(0.8, 0.0)) == BALL).any()


def test_cylinder_top_is_orange_above_its_grey_body():
    lab = labels(cyl=(1.5, 0.0))
    top, body = extent(lab, CYL_TOP), extent(lab, CYL_BODY)
    assert top[1] < body[0] + 1


def test_rgb_uses_the_palette():
    img = CAM.render(labels(ball=(1.0, 0.0)))
    assert img.shape == (60, 80, 3) and img.dtype == np.uint8
    assert (img[labels(ball=(1.0, 0.0)) == BALL] == (255, 60, 170)).all()
