"""Shared geometry against hand-computed cases (pure numpy)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mjnav import geometry

BOX = np.array([[1.0, 1.0, 2.0, 3.0]])  # x in [1, 2], y in [1, 3]


def test_point_box_distances():
    pts = np.array([[0.0, 0.0], [1.5, 2.0], [3.0, 2.0], [4.0, 7.0]])
    d = geometry.box_distances(pts, BOX)[:, 0]
    np.testing.assert_allclose(d, [math.sqrt(2), 0.0, 1.0, math.hypot(2.0, 4.0)])
    boxes = np.vstack([BOX, [[3.5, 0.0, 4.0, 10.0]]])
    np.testing.assert_allclose(geometry.clearance(pts, boxes), [math.sqrt(2), 0.0, 0.5, 0.0])
    assert np.isinf(geometry.clearance(pts, np.zeros((0, 4)))).all()


def test_segment_box_distance():
    p = np.array
    # Passing under the box at y = 0: 1 m below its bottom edge.
    assert geometry.segment_box_distance(p([0.0, 0.0]), p([3.0, 0.0]), BOX)[0] == 1.0
    # A diagonal passing the corner (2, 1): the distance from the corner to x + y = 2 + 1 - 1.
    d = geometry.segment_box_distance(p([2.0, 0.0]), p([3.0, 1.0]), BOX)[0]
    assert d == pytest.approx(math.sqrt(2) / 2)
    # Crossing the box, and a degenerate segment inside it.
    assert geometry.segment_box_distance(p([0.0, 2.0]), p([3.0, 2.0]), BOX)[0] == 0.0
    assert geometry.segment_box_distance(p([1.5, 2.0]), p([1.5, 2.0]), BOX)[0] == 0.0
    # Ends far away, the middle 0.25 m from the left face.
    d = geometry.segment_box_distance(p([0.75, -5.0]), p([0.75, 9.0]), BOX)[0]
    assert d == pytest.approx(0.25)


def test_segments_cross_boxes_in_space():
    boxes = np.array([[1.0, -1.0, 0.0, 2.0, 1.0, 1.0]])  # a 1 m cube
    starts = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 1.5], [0.0, 0.0, 2.5]])
    # Rising to (3, 0, 1.5): through the cube (at x = 1, z is 0.83), then over it twice.
    got = geometry.segments_cross_boxes(starts, np.array([3.0, 0.0, 1.5]), boxes)
    assert got.tolist() == [True, False, False]
    # Sliding along the top face only grazes it (open boxes).
    top = geometry.segments_cross_boxes(np.array([[0.0, 0.0, 1.0]]), np.array([3.0, 0, 1.0]), boxes)
    assert top.tolist() == [False]


def test_wall_boxes():
    walls = [((0.0, 0.0), (4.0, 0.0), (0.0, 1.0)), ((4.0, 0.0), (4.0, 3.0), (-1.0, 0.0))]
    np.testing.assert_allclose(
        geometry.wall_boxes(walls, 0.1), [[0.0, -0.1, 4.0, 0.0], [4.0, 0.0, 4.1, 3.0]]
    )
    np.testing.assert_allclose(
        geometry.wall_boxes(walls, 0.1, overlap=0.1),
        [[-0.1, -0.1, 4.1, 0.0], [4.0, -0.1, 4.1, 3.1]],
    )


def test_largest_component():
    cells = [(0, 0), (0, 1), (5, 5), (5, 6), (6, 6), (9, 9)]
    assert geometry.largest_component(cells) == [(5, 5), (5, 6), (6, 6)]
    # A closed edge splits the component; the first of two equal ones wins.
    cut = geometry.largest_component(cells, lambda a, b: {a, b} != {(5, 6), (6, 6)})
    assert cut == [(0, 0), (0, 1)]
    assert geometry.largest_component([]) == []


def test_grid_distances():
    free = np.ones((3, 3), dtype=bool)
    free[1, 1] = False
    goal = np.zeros_like(free)
    goal[0, 0] = True
    d = geometry.grid_distances(free, goal, 0.1, cut_corners=False)
    assert d[0, 0] == 0.0 and d[0, 2] == pytest.approx(0.2) and np.isinf(d[1, 1])
    # Around the blocked centre: no corner cutting means two straight steps, not a diagonal.
    assert d[1, 2] == pytest.approx(0.3)
    assert d[2, 2] == pytest.approx(0.4)
    cut = geometry.grid_distances(free, goal, 0.1, cut_corners=True)
    assert cut[2, 2] == pytest.approx(0.2 + 0.1 * math.sqrt(2))


def test_camera_frame_and_xmat():
    fwd, right, up = geometry.camera_frame(90.0, 0.0)
    np.testing.assert_allclose(fwd, [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(right, [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(up, [0, 0, 1], atol=1e-12)
    fwd, _, up = geometry.camera_frame(0.0, 30.0)  # looking down 30 degrees
    np.testing.assert_allclose(fwd, [math.cos(math.pi / 6), 0, -0.5], atol=1e-12)
    assert fwd @ up == pytest.approx(0.0)
    m = geometry.camera_xmat(0.0, 0.0).reshape(3, 3)
    np.testing.assert_allclose(m[:, 2], [-1, 0, 0], atol=1e-12)  # MuJoCo cameras look along -z


def test_spheres_screen_rect_holds_every_projected_surface_point():
    """The rectangle is conservative: points sampled on each sphere's surface, projected through
    the pinhole (GL order: column from the left, row from the bottom), fall inside it."""
    rng = np.random.default_rng(0)
    size, tan_half = 64, 1.0
    xmat = geometry.camera_xmat(30.0, 30.0).reshape(3, 3)
    eye = np.array([1.0, 2.0, 1.5])
    right, up, fwd = xmat[:, 0], xmat[:, 1], -xmat[:, 2]
    checked = 0
    for _ in range(200):
        n = int(rng.integers(1, 4))
        centres = eye + fwd * rng.uniform(0.5, 4.0, (n, 1))
        centres += right * rng.uniform(-2, 2, (n, 1)) + up * rng.uniform(-2, 2, (n, 1))
        radii = rng.uniform(0.02, 0.3, n)
        rect = geometry.spheres_screen_rect(centres, radii, eye, xmat, tan_half, size)
        dirs = rng.normal(size=(n, 500, 3))
        pts = (
            centres[:, None] + radii[:, None, None] * dirs / np.linalg.norm(dirs, axis=2)[..., None]
        )
        rel = pts.reshape(-1, 3) - eye
        z = rel @ fwd
        col = (rel @ right / (z * tan_half) + 1) / 2 * size
        row = (rel @ up / (z * tan_half) + 1) / 2 * size
        on_image = (col >= 0) & (col < size) & (row >= 0) & (row < size)
        if rect is None:
            assert not on_image.any()
            continue
        c0, r0, w, h = rect
        assert c0 >= 0 and r0 >= 0 and c0 + w <= size and r0 + h <= size
        assert ((col[on_image] >= c0) & (col[on_image] <= c0 + w)).all()
        assert ((row[on_image] >= r0) & (row[on_image] <= r0 + h)).all()
        checked += int(on_image.any())
    assert checked > 100


def test_spheres_screen_rect_edge_cases():
    xmat = geometry.camera_xmat(0.0, 0.0).reshape(3, 3)  # looking along +x
    eye = np.zeros(3)
    empty = np.zeros((0, 3))
    assert geometry.spheres_screen_rect(empty, np.zeros(0), eye, xmat, 1.0, 32) is None
    # Reaching the eye's plane: any pixel may be covered.
    near = np.array([[0.1, 0.0, 0.0]])
    assert geometry.spheres_screen_rect(near, np.array([0.2]), eye, xmat, 1.0, 32) == (0, 0, 32, 32)
    # Wholly left of the view (the camera's right is -y when looking along +x).
    left = np.array([[1.0, 5.0, 0.0]])
    assert geometry.spheres_screen_rect(left, np.array([0.1]), eye, xmat, 1.0, 32) is None
    # Dead ahead and small: a few pixels about the centre.
    ahead = np.array([[4.0, 0.0, 0.0]])
    c0, r0, w, h = geometry.spheres_screen_rect(ahead, np.array([0.05]), eye, xmat, 1.0, 32)
    assert c0 < 16 < c0 + w and r0 < 16 < r0 + h and w <= 6 and h <= 6


def test_clearance_is_the_nearest_box_distance_bit_for_bit():
    """Blockwise (``_CLEARANCE_BLOCK`` boxes at a time) it equals the full matrix's minimum."""
    rng = np.random.default_rng(3)
    points = rng.uniform(0.0, 12.0, (700, 2))
    lo = rng.uniform(0.0, 12.0, (3 * geometry._CLEARANCE_BLOCK + 5, 2))
    boxes = np.concatenate([lo, lo + rng.uniform(0.05, 1.0, lo.shape)], axis=1)
    got = geometry.clearance(points, boxes)
    assert np.array_equal(got, geometry.box_distances(points, boxes).min(axis=1))
    assert (got == 0.0).any() and (got > 0.0).any()  # points inside boxes and outside
    assert np.isinf(geometry.clearance(points, boxes[:0])).all()


# ----------------------------------------------------------------------------- doorways


def _headings_through(eye, rect, n=4000):
    """Headings (radians) from `eye` to points sampled over `rect` (a brute-force arc)."""
    rng = np.random.default_rng(0)
    x0, y0, x1, y1 = rect
    pts = np.stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)], 1)
    corners = np.array([[x0, y0], [x1, y0], [x0, y1], [x1, y1]])
    pts = np.vstack([pts, corners])
    return np.arctan2(pts[:, 1] - eye[1], pts[:, 0] - eye[0])


def _in_arc(headings, arc):
    return np.abs(geometry._wrap(headings - arc[0])) <= arc[1] + 1e-9


def test_rect_arc_holds_every_heading_through_the_box_and_no_more():
    rect = (2.0, -0.5, 2.1, 0.5)  # a doorway 2 m ahead along +x, 1 m wide
    for eye in [(0.0, 0.0), (1.0, 3.0), (5.0, -1.0), (2.05, -3.0)]:
        arc = geometry.rect_arc(eye, rect)
        heads = _headings_through(eye, rect)
        assert _in_arc(heads, arc).all()
        # Tight: both ends of the arc are the headings of some corner.
        gaps = np.abs(geometry._wrap(heads - arc[0]))
        assert gaps.max() == pytest.approx(arc[1], abs=1e-5)
    assert geometry.rect_arc((2.05, 0.0), rect) == geometry.EVERY_HEADING
    # Straight ahead at 2 m: +-atan(0.5 / 2) around heading 0 (the near face is the wider).
    c, h = geometry.rect_arc((0.0, 0.0), rect)
    assert c == pytest.approx(0.0) and h == pytest.approx(math.atan(0.5 / 2.0), abs=1e-5)


def test_arc_intersection():
    deg = math.radians
    a = (deg(10), deg(20))  # -10 .. 30 degrees
    b = (deg(40), deg(15))  # 25 .. 55
    c, h = geometry.arc_intersection(a, b)
    lo, hi = math.degrees(c - h), math.degrees(c + h)
    assert lo == pytest.approx(25, abs=1e-3) and hi == pytest.approx(30, abs=1e-3)
    assert geometry.arc_intersection(a, (deg(90), deg(10))) is None
    # Across the wrap at 180 degrees, and with every heading.
    c, h = geometry.arc_intersection((deg(175), deg(10)), (deg(-175), deg(10)))
    assert math.degrees(geometry._wrap(c)) == pytest.approx(-180, abs=1e-6) or math.degrees(
        c
    ) == pytest.approx(180)
    assert math.degrees(h) == pytest.approx(5, abs=1e-3)
    assert geometry.arc_intersection(geometry.EVERY_HEADING, a) == a
    assert geometry.arc_intersection(a, geometry.EVERY_HEADING) == a


@pytest.mark.parametrize("pitch", [-30.0, 0.0, 30.0])
def test_view_arc_holds_the_heading_of_every_ray_in_the_view(pitch):
    t = 1.0  # 90 degree square view
    rng = np.random.default_rng(1)
    for yaw in (0.0, 45.0, 170.0, 270.0):
        fwd, right, up = geometry.camera_frame(yaw, pitch)
        arc = geometry.view_arc(geometry.camera_xmat(yaw, pitch), t)
        assert arc[1] < math.pi / 2
        u, v = rng.uniform(-t, t, (2, 5000))
        u, v = np.r_[u, -t, -t, t, t], np.r_[v, -t, t, -t, t]  # and the four corner rays
        rays = fwd[None] + u[:, None] * right[None] + v[:, None] * up[None]
        heads = np.arctan2(rays[:, 1], rays[:, 0])
        assert _in_arc(heads, arc).all()
        # Tight: the corner rays reach the arc's ends.
        gaps = np.abs(geometry._wrap(heads - arc[0]))
        assert gaps.max() == pytest.approx(arc[1], abs=1e-5)
    # At a 60 degree horizon a 90 degree view holds the vertical: every heading.
    assert geometry.view_arc(geometry.camera_xmat(0.0, 60.0), t) == geometry.EVERY_HEADING


def test_discs_in_arcs_against_sampled_headings():
    rng = np.random.default_rng(2)
    eye = np.array([0.3, -0.2])
    centres = rng.uniform(-4, 4, (300, 2))
    radii = rng.uniform(0.05, 1.0, 300)
    arcs = np.array([[0.4, 0.3], [2.5, 0.05], [-1.5, 1.2], [0.0, math.pi]])
    got = geometry.discs_in_arcs(eye, centres, radii, arcs)
    # Brute force: headings to points sampled on each disc.
    ang = rng.uniform(0, 2 * math.pi, 400)
    rad = np.sqrt(rng.uniform(0, 1, 400))
    for i in range(len(centres)):
        pts = centres[i] + radii[i] * rad[:, None] * np.stack([np.cos(ang), np.sin(ang)], 1)
        inside = np.hypot(*(eye - centres[i])) <= radii[i]
        heads = np.arctan2(pts[:, 1] - eye[1], pts[:, 0] - eye[0])
        for a, arc in enumerate(arcs):
            if inside or _in_arc(heads, arc).any():
                assert got[i, a], (i, a)  # conservative: never misses a disc a heading reaches
    assert got[:, 3].all()  # every heading
    assert 0.1 < got[:, :3].mean() < 0.9  # and it does rule discs out


def test_discs_in_arcs_is_exact_away_from_the_tangents():
    """Both ways: a disc meets an arc exactly when the angle between the heading to its centre
    and the arc's centre is at most asin(r / d) plus the half width (cases within 1e-6 rad of
    the tangent left out)."""
    rng = np.random.default_rng(4)
    eye = np.array([-0.7, 1.1])
    centres = rng.uniform(-6, 6, (2000, 2))
    radii = rng.uniform(0.01, 1.5, 2000)
    arcs = np.column_stack([rng.uniform(-math.pi, math.pi, 6), rng.uniform(0.0, 1.5, 6)])
    got = geometry.discs_in_arcs(eye, centres, radii, arcs)
    rel = centres - eye
    dist = np.hypot(rel[:, 0], rel[:, 1])
    outside = dist > radii
    spread = np.arcsin(np.minimum(radii / dist, 1.0))
    gap = np.abs(geometry._wrap(np.arctan2(rel[:, 1], rel[:, 0])[:, None] - arcs[None, :, 0]))
    margin = gap - (spread[:, None] + arcs[None, :, 1])
    clear = outside[:, None] & (np.abs(margin) > 1e-6)
    np.testing.assert_array_equal(got[clear], (margin <= 0)[clear])
    assert got[~outside].all()
    assert 0.05 < got[clear].mean() < 0.95


def test_doorways_against_lines_of_sight_marched_through_a_real_house():
    """On house_p4's plan: lines from eyes on, beside and far from its doorways, marched in
    1 cm steps until they meet an interior wall or leave the house: every room a line enters
    is one that ``sight_arcs`` reaches along an arc holding the line's heading."""
    from mjnav.layout import WALL_THICKNESS
    from mjnav.scenes import build

    layout = build("house_p4").layout
    d = geometry.Doorways(np.array([r.rect for r in layout.rooms]), np.array(layout.doorways))
    walls = geometry.wall_boxes(layout.interior, WALL_THICKNESS)
    w, h = layout.size
    eyes = [((x0 + x1) / 2, (y0 + y1) / 2) for x0, y0, x1, y1 in layout.doorways]
    eyes += [(x + 0.3, y + 0.3) for x, y in eyes] + [(2.0, 2.0), (10.0, 8.0), (17.0, 1.0)]
    steps = np.arange(1, 3000) * 0.01
    entered = 0
    for eye in eyes:
        own, arcs = d.sight_arcs(np.array(eye))
        for heading in np.linspace(-math.pi, math.pi, 720, endpoint=False):
            pts = np.array(eye) + steps[:, None] * [math.cos(heading), math.sin(heading)]
            inside = (pts[:, 0] > 0) & (pts[:, 0] < w) & (pts[:, 1] > 0) & (pts[:, 1] < h)
            blocked = ~inside | geometry.boxes_meet(np.hstack([pts, pts]), walls).any(axis=1)
            stop = int(np.argmax(blocked)) if blocked.any() else len(pts)
            for p in pts[:stop:5]:
                for room in d.rooms_of(p):
                    if room in own:
                        continue
                    entered += 1
                    assert any(
                        abs(geometry._wrap(heading - c)) <= half + 1e-9 for c, half in arcs[room]
                    ), (eye, math.degrees(heading), room)
    assert entered > 1000


# Two rooms side by side (x 0..4 and 4..8, y 0..3) and a third above the first (y 3..6);
# doorways: 1 m wide through x = 4 at y 1..2, and through y = 3 at x 1..2.
ROOMS = np.array([[0.0, 0.0, 4.0, 3.0], [4.0, 0.0, 8.0, 3.0], [0.0, 3.0, 4.0, 6.0]])
DOORS = np.array([[3.95, 1.0, 4.05, 2.0], [1.0, 2.95, 2.0, 3.05]])


def test_doorways_see_through_a_doorway_and_not_through_a_wall():
    d = geometry.Doorways(ROOMS, DOORS)
    assert d.rooms_of((1.0, 1.0)) == [0] and d.rooms_of((4.0, 1.5)) == [0, 1]
    own, arcs = d.sight_arcs(np.array([1.0, 1.5]))
    assert own == [0] and arcs[0] == [geometry.EVERY_HEADING]
    assert len(arcs[1]) == 1 and len(arcs[2]) == 1  # each through its doorway
    # Looking along -x (away from both doorways): neither other room.
    _, arcs = d.sight_arcs(np.array([1.0, 1.5]), (math.pi, 0.3))
    assert arcs[1] == [] and arcs[2] == []
    # From room 1, room 2 lies behind two walls: seen only through both doorways in line.
    _, arcs = d.sight_arcs(np.array([6.0, 1.5]))
    assert arcs[0] and not arcs[2]  # no straight line passes both doorways from (6, 1.5)
    _, arcs = d.sight_arcs(np.array([7.5, 0.6]))
    assert arcs[0] and arcs[2]  # from this corner one does: (7.5, 0.6) -> (4, 1.6) -> (1.9, 2.2)
    assert d.sight_arcs(np.array([9.0, 1.0])) is None  # outside every room
    with pytest.raises(ValueError, match="joins exactly two"):
        geometry.Doorways(ROOMS, np.array([[1.0, 1.0, 2.0, 2.0]]))
