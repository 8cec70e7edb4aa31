"""Stability regions and the stability degree (SPEC §4)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ballast.stability.regions import ConvexRegion, StabilityRegions

RECT = [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]
TRIANGLE = [[0.0, 0.0], [4.0, 0.0], [0.0, 3.0]]  # 3-4-5: inradius 1, incentre (1, 1)


@pytest.fixture()
def paper_regions():
    return StabilityRegions.build(RECT, safety_room=0.1, prohibitive_margin=0.1)


def test_rectangle_degree_is_one_at_centre_zero_on_edges_and_negative_outside(paper_regions):
    d = paper_regions.degree(np.array([[0, 0], [0.3, 0.0], [0.0, -0.2], [0.1, 0.2],
                                       [0.4, 0.0], [0.4, 0.3], [-0.3, 0.5]]))
    expected = [1.0, 0.0, 0.0, 0.0, -0.5, -np.hypot(0.1, 0.1) / 0.2, -0.3 / 0.2]
    np.testing.assert_allclose(d, expected, atol=1e-12)


def test_triangle_degree_uses_its_inradius():
    reg = StabilityRegions.build(TRIANGLE, safety_room=0.5, prohibitive_margin=0.5)
    assert reg.stable.inradius == pytest.approx(1.0, abs=1e-9)
    d = reg.degree(np.array([[1.0, 1.0], [2.0, 0.0], [-1.0, 1.0], [5.0, -1.0], [1.0, 0.5]]))
    np.testing.assert_allclose(d, [1.0, 0.0, -1.0, -np.hypot(1, 1), 0.5], atol=1e-9)


def test_paper_regions_match_the_paper(paper_regions):
    lo, hi = paper_regions.valid.vertices.min(0), paper_regions.valid.vertices.max(0)
    np.testing.assert_allclose([lo, hi], [[-0.2, -0.1], [0.2, 0.1]], atol=1e-12)
    lo, hi = paper_regions.prohibitive.vertices.min(0), paper_regions.prohibitive.vertices.max(0)
    np.testing.assert_allclose([lo, hi], [[-0.4, -0.3], [0.4, 0.3]], atol=1e-12)
    assert paper_regions.stable.inradius == pytest.approx(0.2)
    np.testing.assert_allclose(paper_regions.goal, [0.0, 0.0], atol=1e-12)


def test_paper_valid_region_is_exactly_the_set_of_degree_at_least_one_half(paper_regions):
    pts = np.random.default_rng(3).uniform([-0.45, -0.35], [0.45, 0.35], size=(20000, 2))
    inside = paper_regions.valid.contains(pts)
    np.testing.assert_array_equal(inside, paper_regions.degree(pts) >= 0.5)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=3, max_size=9),
       st.floats(0.05, 0.9))
def test_shrunk_region_is_the_set_at_least_r_inside(points, fraction):
    pts = np.array(points)
    if np.linalg.matrix_rank(pts - pts.mean(0), tol=1e-3) < 2:
        return
    try:
        stable = ConvexRegion.from_points(pts)
    except Exception:  # qhull rejects nearly flat inputs; not what this test is about
        return
    if stable.inradius < 1e-3:
        return
    room = fraction * stable.inradius
    valid = stable.offset(-room)
    samples = np.random.default_rng(0).uniform(pts.min(0), pts.max(0), size=(2000, 2))
    s = stable.signed_distance(samples)
    far = np.abs(s - room) > 1e-9
    np.testing.assert_array_equal(valid.contains(samples)[far], (s >= room)[far])
    assert valid.inradius == pytest.approx(stable.inradius - room, abs=1e-9)
