"""The benchmark suites: every suite builds, reproducibly, and aligned cases are exact."""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import pytest

from apfnav.bench.cases import exact_direction, round_mantissa
from apfnav.bench.suites import DELTAS, HEADINGS, SUITES, build_suite, trap_walls

LOCAL = [s for s in SUITES if not s.startswith("barn")]


@pytest.mark.parametrize("name", LOCAL)
def test_every_suite_builds_with_unique_names_and_its_version(name: str) -> None:
    cases = build_suite(name)
    assert cases
    assert len({c.case for c in cases}) == len(cases)
    for c in cases:
        assert c.suite == name
        assert c.seed == 0
        assert c.scenario.name == f"{name}/{c.case}" or name == "peers"
    if name != "peers":  # the paper's scenarios keep their own version
        assert {c.scenario.version for c in cases} == {SUITES[name].version}


def test_case_counts() -> None:
    counts = {name: len(build_suite(name)) for name in LOCAL}
    assert counts == {
        "sarog": len(HEADINGS) * 2 * 2 * 5,
        "near-sarog": 4 * 2 * 2 * 3 * len(DELTAS) * 2,
        "gnron": 16,
        "clutter": 50,
        "traps": 24,
        "peers": 4,
    }


@pytest.mark.parametrize("name", LOCAL)
def test_a_suite_is_the_same_from_the_same_seed(name: str) -> None:
    a = build_suite(name, seed=3)
    b = build_suite(name, seed=3)
    assert [c.scenario for c in a] == [c.scenario for c in b]
    assert [c.case_seed for c in a] == [c.case_seed for c in b]


def test_clutter_fields_change_with_the_seed_and_keep_start_and_goal_clear() -> None:
    a, b = build_suite("clutter", seed=0), build_suite("clutter", seed=1)
    assert [c.case for c in a] == [c.case for c in b]
    assert all(x.scenario.obstacles != y.scenario.obstacles for x, y in zip(a, b, strict=True))
    for c in a:
        s = c.scenario
        assert len(s.robots) == 2 and s.robots[1].follows == "leader"
        covered = sum(math.pi * o.radius**2 for o in s.obstacles) / 100.0
        density = float(c.case[1:5])
        assert density <= covered < density + math.pi * 0.3**2 / 100.0
        for o in s.obstacles:
            for p in (s.goal.position, *(r.start for r in s.robots)):
                assert math.dist(p, o.position) >= o.radius + 0.6


def test_clutter_density_rises() -> None:
    cases = build_suite("clutter")
    mean = {}
    for c in cases:
        mean.setdefault(c.case[:5], []).append(len(c.scenario.obstacles))
    counts = [sum(v) / len(v) for _, v in sorted(mean.items())]
    assert counts == sorted(counts) and counts[-1] > 5 * counts[0]


def _on_line(p: tuple[float, float], u: tuple[float, float]) -> bool:
    # exact rational arithmetic: p x u == 0, the point on the line through 0 along u
    return Fraction(p[0]) * Fraction(u[1]) == Fraction(p[1]) * Fraction(u[0])


@pytest.mark.parametrize("name", ["sarog", "near-sarog"])
def test_aligned_points_lie_exactly_on_their_line(name: str) -> None:
    for c in build_suite(name):
        s = c.scenario
        heading = int(c.case[1:4])
        u = s.goal.position  # the goal is t = 100 along the line through the leader at 0
        assert s.leader.start == (0.0, 0.0)
        for r in s.robots:
            assert _on_line(r.start, u)
        aligned = "-d" not in c.case
        for o in s.obstacles:
            assert _on_line(o.position, u) == aligned, (c.case, o.position)
        if heading % 90 == 0:  # a zero coordinate, bit for bit
            k = 1 if heading % 180 == 0 else 0
            assert all(r.start[k] == 0.0 for r in s.robots) and s.goal.position[k] == 0.0
            if aligned:
                assert all(o.position[k] == 0.0 for o in s.obstacles)
        elif heading % 45 == 0:  # |x| == |y|, bit for bit
            points = [s.goal.position, *(r.start for r in s.robots)]
            points += [o.position for o in s.obstacles] if aligned else []
            assert all(abs(p[0]) == abs(p[1]) for p in points)


def test_near_sarog_offsets_are_perpendicular_and_on_both_sides() -> None:
    for c in build_suite("near-sarog"):
        s = c.scenario
        delta = float(c.case.split("-d")[1].rsplit("-", 1)[0])
        side = 100.0 if "-paper-" in c.case else 10.0
        gx, gy = s.goal.position
        norm = math.hypot(gx, gy)
        for o in s.obstacles:
            cross = (gx * o.position[1] - gy * o.position[0]) / norm  # > 0: left of the line
            assert cross == pytest.approx(
                delta * side * (1 if c.case.endswith("left") else -1), rel=1e-6, abs=1e-12
            )


def test_exact_direction_keeps_integer_multiples_exact() -> None:
    for heading in HEADINGS:
        u = exact_direction(heading, math.sqrt(2.0))
        assert math.hypot(*u) == pytest.approx(math.sqrt(2.0), rel=1e-7)
        assert math.degrees(math.atan2(u[1], u[0])) % 360 == pytest.approx(heading, abs=1e-6)
        for t in (3, 30, 70, 100):
            p = (t * u[0], t * u[1])
            assert Fraction(p[0]) == t * Fraction(u[0]) and Fraction(p[1]) == t * Fraction(u[1])
    assert round_mantissa(math.pi, 3) == 3.0


def test_gnron_has_lee_nam_hong_and_goals_inside_the_influence() -> None:
    cases = {c.case: c.scenario for c in build_suite("gnron")}
    lee = cases["lee-nam-hong-2010"]
    assert lee.leader.start == (1.0, 1.0) and lee.goal.position == (5.4, 4.6)
    assert [o.position for o in lee.obstacles] == [(5.0, 5.0)]
    for s in cases.values():
        (o,) = s.obstacles
        assert math.dist(o.position, s.goal.position) - o.radius < s.forces.influence_radius
    # phi = 180: the obstacle exactly between the start and the goal, on the x axis
    assert cases["r0.3-phi180"].obstacles[0].position == (5.7, 0.0)


def test_traps_are_closed_walls_across_the_path() -> None:
    for c in build_suite("traps"):
        s = c.scenario
        centres = [o.position for o in s.obstacles]
        r = s.obstacles[0].radius + s.forces.safety_distance
        # consecutive discs overlap: no gap a point robot could pass
        steps = [math.dist(a, b) for a, b in itertools.pairwise(centres)]
        assert max(steps) < 2 * r
        # the wall crosses the straight start-goal line
        along = 0 if s.goal.position[0] else 1
        assert any(abs(p[1 - along]) < r for p in centres)
    assert trap_walls("V", 2.0, 90.0)[0][1] == [6.0, 0.0]


def test_peers_holds_the_pythonrobotics_scene_and_the_paper() -> None:
    cases = {c.case: c.scenario for c in build_suite("peers")}
    pr = cases["pythonrobotics"]
    assert pr.leader.start == (0.0, 10.0) and pr.goal.position == (30.0, 30.0)
    assert [o.position for o in pr.obstacles] == [(15, 25), (5, 15), (20, 26), (25, 25)]
    assert pr.forces.influence_radius == 5.0
    assert math.isinf(cases["pythonrobotics-unbounded"].forces.influence_radius)
    assert len(cases["paper-2"].robots) == 2


def test_unknown_suite() -> None:
    with pytest.raises(KeyError, match="no suite 'nope'"):
        build_suite("nope")
