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
