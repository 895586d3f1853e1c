"""The column camera on constructed scenes: perspective, field of view, occlusion."""

import numpy as np

from study.robot.camera import (
    BALL,
    CYL_BODY,
    CYL_TOP,
    FLOOR,
    SKY,
    WALL,
    Ball,
    Camera,
    CameraSpec,
    Cylinder,
)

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


def ray_circle(obj, x, y, dx, dy):
    """Each column's ray from (x, y) against a round object seen from above: how far along the ray its
    centre lies, the squared distance the ray passes from it, and where the ray hits it."""
    rx, ry = obj.x - x, obj.y - y
    s = rx * dx + ry * dy
    p2 = rx * rx + ry * ry - s * s
    return s, p2, (p2 < obj.radius ** 2) & (s > 0)


def numpy_labels(x, y, heading, balls, cyls, cam=CAM, arena_half=2.0):
    """The camera as numpy over the columns: the vectorised form the compiled loop was written from."""
    spec = cam.spec
    ang = heading + cam.col_angles
    dx, dy = np.cos(ang), np.sin(ang)
    hc = spec.mount_height
    row = lambda dz, depth: cam.cy - cam.focal * dz / depth  # noqa: E731
    with np.errstate(divide="ignore"):
        tx = np.where(dx > 0, (arena_half - x) / dx, np.where(dx < 0, (-arena_half - x) / dx, np.inf))
        ty = np.where(dy > 0, (arena_half - y) / dy, np.where(dy < 0, (-arena_half - y) / dy, np.inf))
    depth = np.maximum(np.minimum(tx, ty), 1e-3) * cam.cos_cols
    spans = [(row(spec.wall_height - hc, depth), row(-hc, depth), WALL), (row(-hc, depth), np.inf, FLOOR)]
    drawn = []
    for b in balls:
        s, p2, hit = ray_circle(b, x, y, dx, dy)
        if hit.any():
            cut = np.sqrt(np.clip(b.radius ** 2 - p2, 0.0, None))
            dz = b.radius - hc
            elev = np.arctan2(dz, s)
            half = np.arcsin(np.clip(cut / np.maximum(np.sqrt(s * s + dz * dz), 1e-6), 0.0, 1.0))
            lim = np.radians(89.0)
            top = cam.cy - cam.focal * np.tan(np.clip(elev + half, -lim, lim)) / cam.cos_cols
            bottom = cam.cy - cam.focal * np.tan(np.clip(elev - half, -lim, lim)) / cam.cos_cols
            drawn.append((np.where(hit, s - cut, np.inf), [(np.where(hit, top, np.inf), np.where(hit, bottom, -np.inf), BALL)]))
    for c in cyls:
        s, p2, hit = ray_circle(c, x, y, dx, dy)
        if hit.any():
            t = s - np.sqrt(np.clip(c.radius ** 2 - p2, 0.0, None))
            d = np.maximum(t, 1e-3) * cam.cos_cols
            r_top, r_mid, r_bot = (row(z - hc, d) for z in (c.height, c.top_from, 0.0))
            drawn.append((np.where(hit, t, np.inf), [(np.where(hit, r_mid, np.inf), np.where(hit, r_bot, -np.inf), CYL_BODY),
                                                     (np.where(hit, r_top, np.inf), np.where(hit, r_mid, -np.inf), CYL_TOP)]))
    if drawn:  # far to near: by the first column every object hits, else by each one's nearest point
        fronts = np.array([front for front, _ in drawn])
        both = np.isfinite(fronts).all(axis=0)
        keys = -fronts[:, int(np.argmax(both))] if both.any() else -fronts.min(axis=1)
        for i in sorted(range(len(drawn)), key=lambda i: keys[i]):
            spans += drawn[i][1]
    lab = np.full((spec.height, spec.width), SKY, dtype=np.uint8)
    for top, bottom, label in spans:
        lab[(cam.rows >= top) & (cam.rows < bottom)] = label
    return lab


def test_the_compiled_camera_paints_what_the_vectorised_geometry_gives_bit_for_bit():
    rng = np.random.default_rng(7)
    with_ball = 0
    for _ in range(400):
        x, y = rng.uniform(-1.8, 1.8, 2)
        heading = rng.uniform(-4.0, 4.0)
        d, bearing = rng.uniform(0.05, 3.0), rng.uniform(-0.7, 0.7)  # mostly in view, often close
        balls = (Ball(x + d * np.cos(heading + bearing), y + d * np.sin(heading + bearing), 0.1),) if rng.random() < 0.85 else ()
        cyls = (Cylinder(*rng.uniform(-1.8, 1.8, 2), 0.12, 0.5, 0.4),) if rng.random() < 0.7 else ()
        got = CAM.render_labels(x, y, heading, 2.0, balls, cyls)
        assert np.array_equal(got, numpy_labels(x, y, heading, balls, cyls))
        with_ball += bool((got == BALL).any())
    assert with_ball > 150  # the sweep did look at the ball, near and far
