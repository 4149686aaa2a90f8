"""How sure a success rate is: the Wilson score interval (eval.py's "95% CI" column), and
whether two policies differ on the same episodes: McNemar's exact test (bench/paired_success.py).

A rate from n episodes is a binomial estimate: at n = 50 a policy that truly succeeds 95 % of the
time scores below 0.95 about half the time, and 0.90 (45 of 50) is consistent with anything from
0.79 to 0.96. The Wilson interval stays inside [0, 1] and is sensible at 0 and n successes,
where the normal approximation collapses to a point.
"""
from __future__ import annotations

import math

Z_95 = 1.959964  # two-sided 95 % quantile of the standard normal


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval (lo, hi) for ``successes`` of ``n`` trials; (0, 1) when n = 0."""
    if n <= 0:
        return 0.0, 1.0
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be in [0, n = {n}], got {successes}")
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Two-sided exact McNemar p-value for paired outcomes: ``only_a`` episodes that policy A
    solved and B did not, ``only_b`` the reverse (episodes both or neither solved carry no
    information). Under "no difference" each discordant episode is a fair coin, so p is twice
    the binomial tail of the smaller count, capped at 1; 1.0 when there is no discordant pair."""
    if only_a < 0 or only_b < 0:
        raise ValueError(f"discordant counts must be >= 0, got {only_a}, {only_b}")
    n = only_a + only_b
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(min(only_a, only_b) + 1)) / 2 ** n
    return min(1.0, 2.0 * tail)
