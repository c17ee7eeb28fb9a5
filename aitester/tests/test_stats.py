"""Path diversity, Wilcoxon, Cliff's delta and MAR on hand-computed examples (and against scipy / brute force)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as scipy_stats

from aitester.stats import (WilcoxonResult, a12_magnitude, cliffs_delta, cliffs_magnitude, episode_diversities,
                            moving_average, path_diversity, path_similarity, vargha_delaney_a12, wilcoxon_signed_rank)


def test_path_similarity_is_twice_the_shared_edges_over_both_lengths():
    assert path_similarity(["a", "b", "c"], ["a", "b", "d"]) == pytest.approx(2 * 2 / 6)
    assert path_similarity(["a", "b"], ["c"]) == 0.0
    assert path_similarity(["a", "b"], ["b", "a"]) == 1.0  # shared edges, whatever the order
    assert path_similarity([], []) == 1.0
    assert path_similarity([], ["a"]) == 0.0


def test_repeated_edges_are_shared_as_a_multiset():
    # a is taken twice by the first path and once by the second: shared a once, b once.
    assert path_similarity(["a", "a", "b"], ["a", "b"]) == pytest.approx(2 * 2 / 5)


def test_path_diversity_of_three_paths_by_hand():
    paths = [["a", "b"], ["a", "c"], ["d"]]
    # PathSim: (1,2) = 2*1/4 = 0.5, (1,3) = 0, (2,3) = 0 -> mean 1/6 -> PD = 5/6
    assert path_diversity(paths) == pytest.approx(5 / 6)
    assert episode_diversities(paths) == pytest.approx([0.75, 0.75, 1.0])
    assert np.mean(episode_diversities(paths)) == pytest.approx(path_diversity(paths))


def test_path_diversity_extremes():
    same = [[("Idle", "arm", "Armed")]] * 4
    assert path_diversity(same) == 0.0
    disjoint = [[1, 2], [3], [4, 5, 6]]
    assert path_diversity(disjoint) == 1.0
    assert math.isnan(path_diversity([[1]]))
    assert all(math.isnan(d) for d in episode_diversities([[1]]))
    # two paths are enough for a diversity: 1 - PathSim of the pair (2*1/4)
    assert path_diversity([["a", "b"], ["a", "c"]]) == pytest.approx(0.5)
    assert episode_diversities([["a", "b"], ["a", "c"]]) == pytest.approx([0.5, 0.5])


def test_wilcoxon_matches_the_exact_distribution_by_hand():
    # five positive differences: W- = 0, exact two-sided p = 2 / 2^5
    r = wilcoxon_signed_rank([2, 4, 6, 8, 10], [1, 2, 3, 4, 5])
    assert (r.statistic, r.n_pairs, r.n_nonzero) == (0.0, 5, 5)
    assert r.pvalue == pytest.approx(2 / 32)


def test_wilcoxon_agrees_with_scipy_and_drops_zero_differences():
    rng = np.random.default_rng(3)
    x = rng.normal(0.6, 0.1, 40)
    y = rng.normal(0.5, 0.1, 40)
    y[:5] = x[:5]
    r = wilcoxon_signed_rank(list(x), list(y))
    expected = scipy_stats.wilcoxon(x[5:], y[5:])
    assert r.n_nonzero == 35
    assert r.pvalue == pytest.approx(expected.pvalue)
    assert r.statistic == pytest.approx(expected.statistic)


def test_wilcoxon_of_identical_samples_is_p_one():
    assert wilcoxon_signed_rank([0.5, 0.2], [0.5, 0.2]) == WilcoxonResult(statistic=0.0, pvalue=1.0, n_pairs=2,
                                                                          n_nonzero=0)


def test_wilcoxon_rejects_unpaired_empty_and_nan_samples_naming_itself():
    with pytest.raises(ValueError, match="equal lengths, got 2 and 3"):
        wilcoxon_signed_rank([1, 2], [1, 2, 3])
    with pytest.raises(ValueError, match=r"^wilcoxon_signed_rank: no pairs$"):
        wilcoxon_signed_rank([], [])
    with pytest.raises(ValueError, match=r"^wilcoxon_signed_rank: the samples contain NaN$"):
        wilcoxon_signed_rank([1.0, math.nan], [1.0, 2.0])


@pytest.mark.parametrize("measure", [cliffs_delta, vargha_delaney_a12])
def test_effect_sizes_refuse_an_empty_sample_naming_the_measure(measure):
    for x, y in (([], [1.0, 2.0]), ([1.0], [])):
        with pytest.raises(ValueError, match=rf"^{measure.__name__}: both samples need values, "
                                             rf"got {len(x)} and {len(y)}$"):
            measure(x, y)


def test_a12_by_hand_ties_counted_half_and_against_brute_force():
    # 1 < 2,2,4 (0); 2 = 2,2 (2 ties) < 4; 3 > 2,2 (2 wins) < 4: (2 + 0.5 * 2) / 9
    assert vargha_delaney_a12([1, 2, 3], [2, 2, 4]) == pytest.approx(3 / 9)
    rng = np.random.default_rng(7)
    x, y = list(rng.integers(0, 5, 7)), list(rng.integers(0, 5, 4))
    brute = sum((xi > yj) + 0.5 * (xi == yj) for xi in x for yj in y) / (len(x) * len(y))
    assert vargha_delaney_a12(x, y) == pytest.approx(brute)


@pytest.mark.parametrize("a12,label", [(0.5, "negligible"), (0.559, "negligible"), (0.441, "negligible"),
                                       (0.44, "small"), (0.639, "small"), (0.64, "medium"), (0.36, "medium"),
                                       (0.3, "medium"), (0.72, "large"), (0.0, "large")])
def test_a12_magnitude_thresholds_of_vargha_and_delaney(a12, label):
    assert a12_magnitude(a12) == label


def test_cliffs_delta_by_hand_and_against_brute_force():
    # 1 < 2,2,4 (-3); 2 = 2,2 and < 4 (-1); 3 > 2,2 and < 4 (+1): (-3) / 9
    assert cliffs_delta([1, 2, 3], [2, 2, 4]) == pytest.approx(-1 / 3)
    assert cliffs_delta([5, 6], [1, 2]) == 1.0
    assert cliffs_delta([1, 2], [5, 6]) == -1.0
    rng = np.random.default_rng(11)
    x, y = rng.integers(0, 5, 30), rng.integers(0, 5, 17)
    brute = sum(np.sign(a - b) for a in x for b in y) / (len(x) * len(y))
    assert cliffs_delta(list(x), list(y)) == pytest.approx(brute)


@pytest.mark.parametrize("delta, label", [(0.0, "negligible"), (0.146, "negligible"), (0.147, "small"),
                                          (-0.329, "small"), (0.33, "medium"), (0.473, "medium"),
                                          (-0.474, "large"), (1.0, "large")])
def test_cliffs_magnitude_thresholds_of_romano(delta, label):
    assert cliffs_magnitude(delta) == label


def test_moving_average_window_and_short_runs():
    assert moving_average([1, 2, 3, 4], 2) == (2, pytest.approx([1.5, 2.5, 3.5]))
    assert moving_average([1, 2, 3, 4], 350) == (4, pytest.approx([2.5]))
    assert moving_average([1, 2, 3], 1) == (1, pytest.approx([1, 2, 3]))
    assert moving_average([1.0] * 351)[0] == 350  # the paper's window by default
    assert moving_average([], 350) == (0, [])
    with pytest.raises(ValueError, match="window must be >= 1"):
        moving_average([1.0], 0)
