"""The statistics of an experiment's report, over training seeds: the IQM with a 95 %
percentile-bootstrap interval (`torchrl.collectors.bootstrap_estimate`), the probability of
improvement P(X better than Y), and a one-sided exact permutation test; and, for paired
comparisons (benchmarks/bundle_vs_checkpoint.py), a sign-flip test and a mean difference.
"""
from __future__ import annotations

CONFIDENCE = 0.95
RESAMPLES = 2000
SEED = 0  # the bootstrap's generator: the same runs give the same intervals


def estimate(values: list[float]) -> dict:
    """IQM over seeds with its bootstrap interval."""
    import torch
    from torchrl.collectors import bootstrap_estimate

    gen = torch.Generator().manual_seed(SEED)
    r = bootstrap_estimate(torch.tensor(values, dtype=torch.float64), statistic="iqm",
                           confidence=CONFIDENCE, num_resamples=RESAMPLES, generator=gen)
    return {"iqm": float(r["estimate"]), "ci_low": float(r["ci_low"]), "ci_high": float(r["ci_high"])}


def probability_of_improvement(x: list[float], y: list[float], lower_is_better: bool) -> dict:
    """P(X better than Y) for two agents' per-seed values (Mann-Whitney: the fraction of
    all (x_i, y_j) pairs where x_i is better, ties half). Its interval is
    `bootstrap_estimate` of the mean over X's seeds of each seed's win fraction against
    every y_j: it resamples X's seeds only (Y's are held fixed), so it is narrower than an
    interval that resamples both."""
    import torch
    from torchrl.collectors import bootstrap_estimate

    a = torch.tensor(x, dtype=torch.float64)[:, None]
    b = torch.tensor(y, dtype=torch.float64)[None, :]
    wins = (a < b) if lower_is_better else (a > b)
    score = wins.double() + 0.5 * (a == b).double()  # [n_x, n_y]
    gen = torch.Generator().manual_seed(SEED)
    r = bootstrap_estimate(score.mean(1), statistic="mean", confidence=CONFIDENCE,
                           num_resamples=RESAMPLES, generator=gen)
    return {"p": float(score.mean()), "ci_low": float(r["ci_low"]), "ci_high": float(r["ci_high"]),
            "n_x": len(x), "n_y": len(y), **permutation_test(x, y, lower_is_better)}


EXACT_LIMIT = 200_000  # relabelings enumerated exactly (10 vs 10 seeds: 184 756)
MONTE_CARLO = 20_000  # random relabelings beyond that (a fixed generator)


def _u(values, in_x, lower_is_better: bool) -> float:
    """Mann-Whitney U of the group `in_x`: pairs (x, y) where x is better, ties half."""
    xs = [v for v, m in zip(values, in_x) if m]
    ys = [v for v, m in zip(values, in_x) if not m]
    sign = -1.0 if lower_is_better else 1.0
    return sum(1.0 if sign * (a - b) > 0 else 0.5 if a == b else 0.0 for a in xs for b in ys)


def permutation_test(x: list[float], y: list[float], lower_is_better: bool) -> dict:
    """One-sided exact permutation p of "X is better than Y" (Mann-Whitney U as the
    statistic): the fraction of all ways to relabel the n_x + n_y runs into groups of
    n_x and n_y whose U is at least the observed one. With 5 vs 5 seeds the smallest
    possible p is 1/252 = 0.004; 3 vs 3 cannot go below 0.05.

    U of a group is its sum of mid-ranks (better is higher) minus n_x (n_x + 1) / 2, the
    same number as counting the pairs it wins with ties half (`_u`), so every relabelling
    costs one sum: 10 vs 10 seeds (184 756 relabellings) take milliseconds."""
    import itertools
    import math
    import random

    import numpy as np

    values, n = list(x) + list(y), len(x) + len(y)
    if not x or not y:
        return {"perm_p": None, "perm_exact": None}
    observed = _u(values, [True] * len(x) + [False] * len(y), lower_is_better)
    ranks = _midranks([-v if lower_is_better else v for v in values])
    total = math.comb(n, len(x))
    if total <= EXACT_LIMIT:
        flat = itertools.chain.from_iterable(itertools.combinations(range(n), len(x)))
        exact, count = True, total
    else:
        rng = random.Random(SEED)
        flat = itertools.chain.from_iterable(rng.sample(range(n), len(x)) for _ in range(MONTE_CARLO))
        exact, count = False, MONTE_CARLO
    groups = np.fromiter(flat, dtype=np.int64, count=count * len(x)).reshape(count, len(x))
    u = ranks[groups].sum(axis=1) - len(x) * (len(x) + 1) / 2
    hits = int((u >= observed - 1e-9).sum())
    return {"perm_p": hits / count, "perm_exact": exact}


def _midranks(values: list[float]):
    """1-based ranks, ascending, tied values sharing the mean of their ranks (float64)."""
    import numpy as np

    v = np.asarray(values, dtype=np.float64)
    order = np.argsort(v, kind="stable")
    ranks = np.empty(len(v), dtype=np.float64)
    i = 0
    while i < len(v):
        j = i
        while j + 1 < len(v) and v[order[j + 1]] == v[order[i]]:
            j += 1
        ranks[order[i:j + 1]] = (i + j) / 2 + 1
        i = j + 1
    return ranks


def paired_sign_flip_test(diffs: list[float]) -> dict:
    """Two-sided exact permutation p for paired samples (e.g. two controllers on the same
    scenarios): under "no difference" each pair's sign is exchangeable, so p is the fraction
    of all 2^n sign flips of the differences whose |sum| is at least the observed |sum|.
    Enumerated exactly up to n = 24 pairs (two halves of 2^(n/2) sums each, summed as a
    grid), so 20 episodes give an exact p with 1 / 2^19 as its floor."""
    import numpy as np

    d = np.asarray(diffs, dtype=np.float64)
    n = len(d)
    if n == 0:
        return {"perm_p": None, "perm_exact": None, "flips": 0}
    if n > 24:
        raise ValueError(f"{n} pairs: the exact sign-flip test enumerates at most 24")

    def half_sums(part):  # [2^k] the sums of every sign pattern of `part`
        signs = 1 - 2 * ((np.arange(2 ** len(part))[:, None] >> np.arange(len(part))) & 1)
        return signs @ part

    a, b = half_sums(d[: n // 2]), half_sums(d[n // 2:])
    observed = abs(d.sum())
    hits = int((np.abs(a[:, None] + b[None, :]) >= observed - 1e-9 * max(1.0, observed)).sum())
    return {"perm_p": hits / 2 ** n, "perm_exact": True, "flips": 2 ** n}


def mean_difference(diffs: list[float]) -> dict:
    """The mean of paired differences with its 95 % percentile-bootstrap interval over the
    pairs (`torchrl.collectors.bootstrap_estimate`, the module's resamples and generator)."""
    import torch
    from torchrl.collectors import bootstrap_estimate

    gen = torch.Generator().manual_seed(SEED)
    r = bootstrap_estimate(torch.tensor(diffs, dtype=torch.float64), statistic="mean",
                           confidence=CONFIDENCE, num_resamples=RESAMPLES, generator=gen)
    return {"mean": float(r["estimate"]), "ci_low": float(r["ci_low"]),
            "ci_high": float(r["ci_high"])}

