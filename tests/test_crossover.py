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


def test_three_lines_through_one_point_hand_over_to_the_fastest():
    """a and b cross c at the same K; of the two, the faster (b) must take over, since beyond that K it is
    ahead of a."""
    c = Candidate("c", 0.0, 1e8)
    a = Candidate("a", 0.01, 2e8)  # crosses c at K = 0.01 / (1e-8 - 5e-9) = 2e6
    b = Candidate("b", 0.015, 4e8)  # crosses c at K = 0.015 / (1e-8 - 2.5e-9) = 2e6
    ranges = best_ranges([c, a, b], 1e4, 1e12)
    assert [r.name for r in ranges] == ["c", "b"]
    assert ranges[0].k_to == pytest.approx(2e6)


def test_ranges_on_a_grid_agree_with_the_exact_ones():
    import numpy as np

    from trbvh.crossover import best_ranges_on_grid, relative_curves

    ks = np.logspace(4, 14, 1001)
    curves = relative_curves([FAST, MID, SLOW, WORSE], ks, SLOW.rays_per_s)
    grid = best_ranges_on_grid(curves, ks)
    exact = best_ranges([FAST, MID, SLOW, WORSE], 1e4, 1e14)
    assert [r.name for r in grid] == [r.name for r in exact]
    for g, e in zip(grid[1:], exact[1:]):
        assert g.k_from == pytest.approx(e.k_from, rel=0.03)  # within a grid step (100 per decade)
    assert max(curves["sweep_sah"]) <= 1.0 and curves["sweep_sah"][-1] == pytest.approx(1.0, rel=1e-3)
    with pytest.raises(ValueError, match="reference"):
        relative_curves([FAST], ks, 0.0)
    with pytest.raises(ValueError, match="values for"):
        best_ranges_on_grid({"a": [1.0]}, ks)


def test_describe_ranges_in_the_papers_words():
    from trbvh.crossover import describe_ranges

    ranges = best_ranges([FAST, MID, SLOW, WORSE], 1e4, 1e14)
    labels = {"lbvh": "LBVH", "trbvh": "TRBVH", "sweep_sah": "SweepSAH"}
    text = describe_ranges(ranges, labels.get)
    assert text == (f"LBVH below {format_k(ranges[0].k_to)}, TRBVH {format_k(ranges[1].k_from)}–"
                    f"{format_k(ranges[1].k_to)}, SweepSAH beyond {format_k(ranges[2].k_from)}")
    assert describe_ranges(best_ranges([MID])) == "trbvh throughout"
