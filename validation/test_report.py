"""Tests of report.py's statistics that do not need Mitsuba (run by .ci/run with the luz-py venv).

The reference-floor correction: relMSE against a noisy reference is the error against the
converged image plus the reference's own variance term; `reference_floor` must estimate that
term from the reference's variance of its mean, and the paired ratios must take it out of both
renderers' means."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import report  # noqa: E402


def noisy(mu, sd, rng):
    return mu + sd * rng.standard_normal(mu.shape)


def test_floor_is_the_relmse_a_noisy_reference_adds():
    rng = np.random.default_rng(7)
    mu = rng.uniform(0.2, 2.0, size=(96, 96, 3))
    ref_sd, img_sd = 0.02 * mu, 0.05 * mu
    ref = noisy(mu, ref_sd, rng)
    floor = report.reference_floor(ref, ref_sd ** 2)
    against_ref = np.mean([report.rel_mse(noisy(mu, img_sd, rng), ref) for _ in range(20)])
    against_truth = np.mean([report.rel_mse(noisy(mu, img_sd, rng), mu) for _ in range(20)])
    # The denominators use the noisy reference: a 2% relative deviation, so 5% tolerance.
    assert abs((against_ref - floor) / against_truth - 1.0) < 0.05
    assert floor > 0.1 * against_truth  # the test would see a missing correction


def test_paired_ratios_remove_the_floor_from_both_means_or_say_unresolved():
    rounds = [{"luz_s": 1.0, "s": 0.5, "luz_relMSE": 0.03, "relMSE": 0.21} for _ in range(3)]
    p = report.paired_ratios(rounds, 0.01)
    assert abs(p["efficiency"] - 0.5 / (0.03 / 0.21)) < 1e-12
    assert abs(p["relMSE_conv"] - 0.02 / 0.20) < 1e-12
    assert abs(p["efficiency_conv"] - 0.5 / 0.1) < 1e-12
    # luz's mean below twice the floor: not resolved.
    assert report.paired_ratios(rounds, 0.02)["efficiency_conv"] is None
    assert report.paired_ratios(rounds)["efficiency_conv"] is None


def test_schedule_ratio_uses_converged_errors_where_both_are_resolved():
    luz = [{"spp": 4, "relMSE": 0.03, "seconds": 1.0}, {"spp": 8, "relMSE": 0.015, "seconds": 2.0}]
    mi = [{"spp": 4, "relMSE": 0.21, "seconds": 0.5}, {"spp": 8, "relMSE": 0.11, "seconds": 1.0}]
    raw, n = report.efficiency_ratio(luz, mi)
    conv, _ = report.efficiency_ratio(luz, mi, 0.01)
    assert n == 2
    assert abs(raw - np.median([0.21 * 0.5 / 0.03, 0.11 * 1.0 / 0.03])) < 1e-12
    # spp 8: luz 0.015 < 2 × 0.01 keeps its raw ratio; spp 4 is corrected.
    assert abs(conv - np.median([0.20 * 0.5 / 0.02, 0.11 * 1.0 / 0.03])) < 1e-12
