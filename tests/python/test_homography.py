"""estimate_homography: a known H under 30 % outliers, recovered, with the outliers flagged."""

import numpy as np
import pytest

import convexstitch as cs

# Exact inliers: the transfer error is rounding only; outliers are moved by >= 40 px, far
# beyond the 5 px threshold.
MAX_H_ERROR = 1e-6
MAX_RMS_PX = 1e-6


def known_scene(n=200, outlier_fraction=0.3, seed=7):
    rng = np.random.default_rng(seed)
    src = rng.uniform([0, 0], [800, 600], size=(n, 2))
    H = np.array([[0.9, 0.08, 30.0], [-0.05, 1.05, 12.0], [1.5e-4, -8e-5, 1.0]])
    p = np.c_[src, np.ones(n)] @ H.T
    dst = p[:, :2] / p[:, 2:]
    outlier = np.zeros(n, dtype=bool)
    outlier[rng.choice(n, int(outlier_fraction * n), replace=False)] = True
    shift = rng.uniform(40, 150, size=(outlier.sum(), 2)) * rng.choice([-1, 1], (outlier.sum(), 2))
    dst[outlier] += shift
    return src, dst, H, outlier


@pytest.mark.parametrize("robust", ["mestimator", "lo-ransac"])
def test_recovers_known_h_under_30_percent_outliers(robust):
    src, dst, H_true, outlier = known_scene()
    result = cs.estimate_homography(src, dst, robust=robust, image_size=(800, 600))
    assert result.ok, result.message
    assert result.status == "ok"
    assert result.H.shape == (3, 3) and result.H.dtype == np.float64
    # The CLI's normalization: unit Frobenius norm, H[2, 2] >= 0.
    assert np.isclose(np.linalg.norm(result.H), 1.0)
    assert result.H[2, 2] >= 0
    H_unit = H_true / np.linalg.norm(H_true)
    assert np.max(np.abs(result.H - H_unit)) < MAX_H_ERROR
    assert result.inliers.dtype == bool and result.inliers.shape == (len(src),)
    np.testing.assert_array_equal(result.inliers, ~outlier)
    assert result.num_inliers == int((~outlier).sum())
    assert result.rms_transfer_error_px < MAX_RMS_PX


def test_failure_is_a_status_not_an_exception():
    src = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    result = cs.estimate_homography(src, src)
    assert not result.ok
    assert result.status == "too_few_points"
    assert result.message
