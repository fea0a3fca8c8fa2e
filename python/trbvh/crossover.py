"""The crossover model of the paper's Fig. 4: which builder is fastest for K rays per frame.

A frame builds the BVH once and then traces K rays: time(K) = build + K / rate. The effective ray throughput
is K / time(K); at K → ∞ it tends to the builder's maximum achievable rate. The builder with the smallest
time(K) is best at K; the upper envelope of the throughput curves is the Pareto frontier.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Candidate:
    """One builder configuration: its build time in seconds and its ray rate in rays per second."""

    name: str
    build_s: float
    rays_per_s: float

    def frame_s(self, k: float) -> float:
        return self.build_s + k / self.rays_per_s

    def effective_rate(self, k: float) -> float:
        return k / self.frame_s(k)


def _check(candidates: list[Candidate]) -> None:
    if not candidates:
        raise ValueError("candidates: at least one builder is needed")
    for c in candidates:
        if not (c.build_s >= 0 and math.isfinite(c.build_s)):
            raise ValueError(f"candidates: {c.name} has build time {c.build_s}")
        if not (c.rays_per_s > 0 and math.isfinite(c.rays_per_s)):
            raise ValueError(f"candidates: {c.name} has ray rate {c.rays_per_s}")


def best_at(candidates: list[Candidate], k: float) -> Candidate:
    """The candidate with the shortest frame for K rays (ties: the one listed first)."""
    _check(candidates)
    return min(candidates, key=lambda c: c.frame_s(k))


def crossover_point(a: Candidate, b: Candidate) -> float | None:
    """The K at which a and b take equal time, or None if one is never slower than the other."""
    inv = 1.0 / a.rays_per_s - 1.0 / b.rays_per_s
    if inv == 0:
        return None
    k = (b.build_s - a.build_s) / inv
    return k if k > 0 else None


@dataclass(frozen=True)
class Range:
    """Builder `name` is the fastest for K in [k_from, k_to)."""

    name: str
    k_from: float
    k_to: float


def best_ranges(candidates: list[Candidate], k_min: float = 1e4, k_max: float = 1e12) -> list[Range]:
    """The ranges of K in [k_min, k_max] where each builder is fastest, in increasing K, with exact boundaries.

    Walking up from k_min, the winner changes only where its line crosses another's; the next winner is the
    one whose crossing with the current winner comes first.
    """
    _check(candidates)
    ranges = []
    k = k_min
    current = best_at(candidates, k)
    while True:
        nxt, k_next = None, math.inf
        for c in candidates:
            if c is current:
                continue
            kc = crossover_point(current, c)
            # Only candidates that trace faster take over as K grows; of several crossing at one K, the fastest.
            if kc is None or kc <= k * (1 + 1e-12) or c.rays_per_s <= current.rays_per_s:
                continue
            if kc < k_next * (1 - 1e-9) or (kc <= k_next * (1 + 1e-9) and c.rays_per_s > nxt.rays_per_s):
                nxt, k_next = c, kc
        if nxt is None or k_next >= k_max:
            ranges.append(Range(current.name, k, k_max))
            return ranges
        ranges.append(Range(current.name, k, k_next))
        current, k = nxt, k_next


def pareto_frontier(candidates: list[Candidate], k_min: float = 1e4, k_max: float = 1e12) -> list[str]:
    """Names of the builders that are fastest somewhere in [k_min, k_max], in increasing K."""
    return [r.name for r in best_ranges(candidates, k_min, k_max)]


def format_k(k: float) -> str:
    """1.5e7 -> '15M', 2.5e10 -> '25G'."""
    for scale, suffix in ((1e12, "T"), (1e9, "G"), (1e6, "M"), (1e3, "K")):
        if k >= scale:
            v = k / scale
            return f"{v:.0f}{suffix}" if v >= 10 else f"{v:.1f}{suffix}"
    return f"{k:.0f}"


def relative_curves(candidates: list[Candidate], ks, reference: float) -> dict[str, list[float]]:
    """Each candidate's effective rate K / time(K) at every K of ``ks``, divided by ``reference`` (Fig. 4 divides
    by SweepSAH's maximum achievable rate)."""
    _check(candidates)
    if not (reference > 0 and math.isfinite(reference)):
        raise ValueError(f"reference: expected a positive finite rate, got {reference}")
    return {c.name: [c.effective_rate(k) / reference for k in ks] for c in candidates}


def best_ranges_on_grid(curves: dict[str, list[float]], ks) -> list[Range]:
    """The ranges of K where each curve is highest, for curves known only at the points ``ks`` (increasing),
    such as averages over scenes; a boundary is placed halfway (geometrically) between two grid points."""
    ks = list(ks)
    names = list(curves)
    if not names or not ks:
        raise ValueError("curves: at least one curve and one K are needed")
    for name in names:
        if len(curves[name]) != len(ks):
            raise ValueError(f"curves: {name} has {len(curves[name])} values for {len(ks)} K")
    winners = [max(names, key=lambda n: curves[n][i]) for i in range(len(ks))]
    ranges, start = [], ks[0]
    for i in range(1, len(ks)):
        if winners[i] != winners[i - 1]:
            boundary = math.sqrt(ks[i - 1] * ks[i])
            ranges.append(Range(winners[i - 1], start, boundary))
            start = boundary
    ranges.append(Range(winners[-1], start, ks[-1]))
    return ranges


def describe_ranges(ranges: list[Range], label=lambda name: name) -> str:
    """'LBVH below 7.0M, TRBVH 7.0M–25G, SweepSAH beyond 25G' from ranges in increasing K."""
    if len(ranges) == 1:
        return f"{label(ranges[0].name)} throughout"
    parts = []
    for i, r in enumerate(ranges):
        if i == 0:
            parts.append(f"{label(r.name)} below {format_k(r.k_to)}")
        elif i == len(ranges) - 1:
            parts.append(f"{label(r.name)} beyond {format_k(r.k_from)}")
        else:
            parts.append(f"{label(r.name)} {format_k(r.k_from)}–{format_k(r.k_to)}")
    return ", ".join(parts)
