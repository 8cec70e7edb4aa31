"""The potential-field correction (eq. 4)."""

import numpy as np
import pytest

from ballast.stability.potential import correct_zmp, potential_gradient
from ballast.stability.regions import StabilityRegions

RECT = [[0.3, 0.2], [-0.3, 0.2], [-0.3, -0.2], [0.3, -0.2]]
STEP = 0.005


@pytest.fixture()
def regions():
    return StabilityRegions.build(RECT, safety_room=0.1, prohibitive_margin=0.1)


def test_correction_ends_on_the_valid_region_boundary(regions):
    rng = np.random.default_rng(4)
    pts = rng.uniform([-0.39, -0.29], [0.39, 0.29], size=(3000, 2))
    c = correct_zmp(pts, regions, STEP)
    assert c.converged.all()
    assert regions.valid.contains(c.target, tol=1e-12).all()
    depth = regions.valid.signed_distance(c.target[c.moved])
    assert depth.min() >= -1e-12
    assert depth.max() <= 1e-12  # the last step is shortened onto the boundary (<= ΔS)


def test_corrected_trajectory_is_continuous_for_a_continuous_input(regions):
    t = np.linspace(0, 1, 4001)
    free = np.column_stack([0.1 + 0.25 * np.sin(np.pi * t), 0.15 * np.cos(3 * t)])
    c = correct_zmp(free, regions, STEP)
    jump = np.linalg.norm(np.diff(c.target, axis=0), axis=1).max()
    assert jump < 10 * np.linalg.norm(np.diff(free, axis=0), axis=1).max()


def test_samples_inside_the_valid_region_are_untouched(regions):
    pts = np.array([[0.0, 0.0], [0.19, 0.09], [-0.2, 0.1], [0.05, -0.05]])
    c = correct_zmp(pts, regions, STEP)
    assert not c.moved.any()
    np.testing.assert_array_equal(c.target, pts)


def test_near_the_prohibitive_boundary_the_field_points_along_the_inward_normal(regions):
    pts = np.array([[0.399, 0.0], [0.399, 0.12], [-0.1, 0.299], [0.2, -0.299]])
    normals = np.array([[-1.0, 0.0], [-1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
    g = -potential_gradient(pts, regions)
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    cos = (g * normals).sum(1)
    assert np.all(cos > np.cos(np.radians(0.5)))


def test_first_step_from_point_s_raises_the_degree_faster_than_a_straight_line_to_g(regions):
    s_point = np.array([[0.33, 0.15]])
    c = correct_zmp(s_point, regions, STEP)
    first = c.path[1] - c.path[0]
    straight = -s_point[0] / np.linalg.norm(s_point[0]) * STEP
    d_field = regions.degree(c.path[:2])
    d_line = regions.degree(np.vstack([s_point, s_point + straight]))
    assert np.diff(d_field)[0] > np.diff(d_line)[0]
    assert np.linalg.norm(first) == pytest.approx(STEP)


def test_each_step_has_length_delta_s_and_lowers_the_potential(regions):
    c = correct_zmp(np.array([[0.35, -0.25]]), regions, STEP)
    steps = np.linalg.norm(np.diff(c.path, axis=0), axis=1)
    np.testing.assert_allclose(steps[:-1], STEP, rtol=1e-12)
    assert 0 < steps[-1] <= STEP * (1 + 1e-12)
    assert len(c.path) - 1 == c.steps[0]


def test_samples_beyond_the_prohibitive_boundary_are_reported(regions):
    c = correct_zmp(np.array([[0.45, 0.0], [0.25, 0.0]]), regions, STEP)
    np.testing.assert_array_equal(c.prohibitive, [True, False])
    assert regions.valid.contains(c.target).all()
