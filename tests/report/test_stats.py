"""The paired statistics of benchmarks/bundle_vs_checkpoint.py: an exact sign-flip p and a bootstrap mean."""
import itertools

import pytest

from pmfsm.report.stats import mean_difference, paired_sign_flip_test


def _brute(d):
    obs = abs(sum(d))
    flips = list(itertools.product((1, -1), repeat=len(d)))
    return sum(abs(sum(s * x for s, x in zip(f, d))) >= obs - 1e-12 for f in flips) / len(flips)


@pytest.mark.parametrize("d", [[0.3, -0.1, 0.2, 0.5, -0.4, 0.05, 0.0],
                               [1.0, 1.0, -1.0, 2.0], [0.1, 0.2, 0.3, 0.4, 0.5]])
def test_sign_flip_p_is_the_exact_enumeration(d):
    assert paired_sign_flip_test(d)["perm_p"] == pytest.approx(_brute(d))


def test_sign_flip_p_of_twenty_same_signed_differences_is_its_floor():
    r = paired_sign_flip_test([0.1 + 0.01 * i for i in range(20)])
    assert r["perm_exact"] and r["flips"] == 2 ** 20
    assert r["perm_p"] == pytest.approx(2 / 2 ** 20)  # all + or all -
    assert paired_sign_flip_test([0.0] * 20)["perm_p"] == 1.0  # identical: no evidence


def test_mean_difference_interval_holds_the_mean():
    r = mean_difference([0.5, -0.2, 0.1, 0.3, 0.0, 0.4])
    assert r["mean"] == pytest.approx(1.1 / 6, rel=1e-6)
    assert r["ci_low"] <= r["mean"] <= r["ci_high"] and r["ci_low"] < r["ci_high"]


def test_a_small_exact_p_is_printed_as_itself_not_as_zero():
    from pmfsm.experiment.render import _p
    from pmfsm.report.stats import permutation_test

    p = permutation_test([9.0] * 5, [float(i) for i in range(9)], lower_is_better=False)["perm_p"]
    assert p == 1 / 2002  # 5 vs 9 seeds, every X above every Y: the smallest p there is
    assert _p(p) == "0.0005" and _p(0.0312) == "0.031" and _p(1 / 1024) == "0.00098"
