"""Paired comparisons of two methods scored on the same items, for claims that carry their
uncertainty: a bootstrap interval of a mean difference, an exact sign test, a one-sided t-test
over seeds, and Holm's correction of the p-values of a family of claims.

Pairs are the rows two reports both have, matched by (image ``key``, ``instance_id``). Rows are
not independent: the images of one scene (the generator's views of it) share objects, foam and
light, so the bootstrap resamples *units*, all rows of a unit together, the unit being the
scene (:attr:`manifests.Sample.scene`, read from the dataset by :func:`scenes_of`); the sign test
over grasp trials counts one pair per object of a scene, its outcome averaged over the views.
Without a scene map each image is its own unit. The bootstrap is seeded, so an interval is the
same on every run.
"""
from __future__ import annotations

import math
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

import manifests

BOOTSTRAP_DRAWS = 2000


@dataclass
class Pairs:
    """The ``field`` values ``a``, ``b`` (n,) of the rows two reports share, with each pair's row
    ``keys`` and ``instance_ids``."""

    a: np.ndarray
    b: np.ndarray
    keys: list[Hashable]
    instance_ids: list[int]

    def __len__(self) -> int:
        return len(self.a)

    def units(self, scenes: Mapping[Hashable, Hashable] | None, *, per_object: bool = False) -> list[str]:
        """Each pair's unit: its image's scene (``scenes[key]``; the key itself when unknown), or
        with ``per_object`` the object in that scene."""
        scene = [scenes.get(k, k) if scenes else k for k in self.keys]
        if per_object:
            return [f"{s}/{i}" for s, i in zip(scene, self.instance_ids)]
        return [str(s) for s in scene]


def paired(rows_a: list[dict], rows_b: list[dict], field: str) -> Pairs:
    """The ``field`` values of the rows both lists have, paired by (key, instance_id); rows where
    either value is ``None`` are left out."""
    b = {(r["key"], r["instance_id"]): r[field] for r in rows_b}
    rows = [(r, b[(r["key"], r["instance_id"])]) for r in rows_a if (r["key"], r["instance_id"]) in b]
    rows = [(r, y) for r, y in rows if r[field] is not None and y is not None]
    return Pairs(np.array([r[field] for r, _ in rows]), np.array([y for _, y in rows]),
                 [r["key"] for r, _ in rows], [r["instance_id"] for r, _ in rows])


def scenes_of(dataset: str | Path | manifests.Dataset) -> dict[str, str]:
    """``{image key: scene}`` of every image of ``dataset``."""
    with manifests.opened(dataset) as ds:
        return {sample.key: sample.scene for sample in ds}


def unit_sums(values: np.ndarray, units: list[str] | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(units, sum of values, count)`` per distinct unit, in sorted unit order."""
    labels, inverse = np.unique(np.asarray(units), return_inverse=True)
    return labels, np.bincount(inverse, weights=np.asarray(values, dtype=float)), np.bincount(inverse)


def unit_means(values: np.ndarray, units: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """``(units, mean of values)`` per distinct unit, in sorted unit order."""
    labels, sums, counts = unit_sums(values, units)
    return labels, sums / counts


def bootstrap_difference(a: np.ndarray, b: np.ndarray, *, units: list[str] | None = None, level: float = 0.95,
                         seed: int = 0) -> tuple[float, float]:
    """The ``level`` percentile interval of mean(a - b) over ``BOOTSTRAP_DRAWS`` resamples of the
    ``units`` (a, b (n,) aligned; every pair its own unit when None): each draw takes units with
    replacement, all pairs of a unit together, and averages over the pairs it took."""
    if len(a) == 0:
        raise ValueError("no pairs to compare")
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    _, sums, counts = unit_sums(d, np.arange(len(d)) if units is None else units)
    draws = np.random.default_rng(seed).integers(0, len(sums), size=(BOOTSTRAP_DRAWS, len(sums)))
    means = sums[draws].sum(axis=1) / counts[draws].sum(axis=1)
    tail = (1 - level) / 2 * 100
    lo, hi = np.percentile(means, [tail, 100 - tail])
    return float(lo), float(hi)


def sign_test(a: np.ndarray, b: np.ndarray) -> tuple[int, int, float]:
    """Exact two-sided sign test of paired scores (n,) each (bool outcomes or per-unit rates): the
    pairs where ``a`` is higher, where ``b`` is, and the p-value of so uneven a split under no
    difference (ties left out)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    wins, losses = int((a > b).sum()), int((a < b).sum())
    n = wins + losses
    if n == 0:
        return 0, 0, 1.0
    tail = sum(math.comb(n, k) for k in range(min(wins, losses) + 1)) / 2 ** n
    return wins, losses, min(1.0, 2 * tail)


def unit_sign_test(a: np.ndarray, b: np.ndarray, units: list[str]) -> tuple[int, int, float, int]:
    """:func:`sign_test` on the per-unit means of paired outcomes; also returns the unit count."""
    labels, mean_a = unit_means(a, units)
    _, mean_b = unit_means(b, units)
    return (*sign_test(mean_a, mean_b), len(labels))


def paired_t_test(leads: list[float]) -> tuple[float, float]:
    """One-sided one-sample t-test that the mean of per-seed ``leads`` is above 0: ``(t, p)`` on
    n - 1 degrees of freedom (the paired t-test over seeds of two methods' scores). Leads that are
    all the same (integer counts can tie) leave the t-test undefined (t infinite, p 0 at any n):
    their p is then the exact one-sided sign test's, 0.5^n when they are positive, 1 otherwise."""
    if len(leads) < 2:
        raise ValueError("a t-test over seeds needs at least two seeds")
    x = np.asarray(leads, dtype=float)
    sd = float(x.std(ddof=1))
    if sd == 0:
        ahead = bool(x.mean() > 0)
        return (math.inf if ahead else -math.inf), (0.5 ** len(x) if ahead else 1.0)
    t = float(x.mean() / (sd / math.sqrt(len(x))))
    return t, float(stats.t.sf(t, len(x) - 1))


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values of one family of tests, in the order given: the k-th
    smallest of m p-values times m - k + 1, kept from falling below any smaller one's, at most 1.
    Claims supported at adjusted p < alpha keep the chance of any false one in the family <= alpha."""
    adjusted, running = [0.0] * len(p_values), 0.0
    for rank, i in enumerate(sorted(range(len(p_values)), key=lambda i: p_values[i])):
        running = max(running, min(1.0, (len(p_values) - rank) * float(p_values[i])))
        adjusted[i] = running
    return adjusted
