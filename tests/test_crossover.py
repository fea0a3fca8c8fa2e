"""The crossover model of Fig. 4 on hand-made numbers whose answers are known."""

import math

import pytest

from trbvh.crossover import Candidate, best_at, best_ranges, crossover_point, format_k, pareto_frontier

FAST = Candidate("lbvh", build_s=0.01, rays_per_s=1e8)
MID = Candidate("trbvh", build_s=0.05, rays_per_s=2e8)
SLOW = Candidate("sweep_sah", build_s=3.0, rays_per_s=2.1e8)
WORSE = Candidate("never", build_s=1.0, rays_per_s=0.5e8)


def test_crossover_point_solves_equal_frame_times():
    k = crossover_point(FAST, MID)
    assert FAST.frame_s(k) == pytest.approx(MID.frame_s(k))
    assert k == pytest.approx(0.04 / (1e-8 - 0.5e-8))


def test_no_crossover_when_one_dominates():
    assert crossover_point(MID, WORSE) is None


def test_best_at_picks_the_shortest_frame():
    assert best_at([FAST, MID, SLOW], 1e4).name == "lbvh"
    assert best_at([FAST, MID, SLOW], 1e9).name == "trbvh"
    assert best_at([FAST, MID, SLOW], 1e13).name == "sweep_sah"


def test_ranges_cover_the_span_and_switch_at_crossovers():
    ranges = best_ranges([FAST, MID, SLOW, WORSE], 1e4, 1e14)
    assert [r.name for r in ranges] == ["lbvh", "trbvh", "sweep_sah"]
    assert ranges[0].k_from == 1e4 and ranges[-1].k_to == 1e14
    assert ranges[0].k_to == pytest.approx(crossover_point(FAST, MID))
    assert ranges[1].k_to == pytest.approx(crossover_point(MID, SLOW))
    for r in ranges:
        mid = math.sqrt(r.k_from * r.k_to)
        assert best_at([FAST, MID, SLOW, WORSE], mid).name == r.name


def test_pareto_frontier_leaves_out_dominated_builders():
    assert "never" not in pareto_frontier([FAST, MID, SLOW, WORSE])


def test_bad_candidates_are_refused():
    with pytest.raises(ValueError, match="ray rate"):
        best_at([Candidate("x", 0.1, 0.0)], 1e6)
    with pytest.raises(ValueError, match="at least one"):
        best_ranges([])


def test_format_k():
    assert format_k(7e6) == "7.0M" and format_k(2.5e10) == "25G" and format_k(150e9) == "150G"
