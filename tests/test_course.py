"""Courses: the bundled ones, TOML round trips, and errors that name the key."""

import copy
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot.sim.course import Course, InvalidCourseError, bundled_courses, load_course
from robot.sim.terrain import Bumps, Flat, RoughGround, Slope, Steps


def test_bundled_courses_load_and_reach_their_goal():
    names = bundled_courses()
    assert {"flat", "paper_experiment", "paper_simulation", "rough"} <= set(names)
    for name in names:
        course = load_course(name)
        assert course.name == name
        assert 0 < course.goal_m <= course.length_m


def test_flat_course_is_three_metres_of_level_ground():
    course = load_course("flat")
    x = np.linspace(-1.0, 4.0, 101)
    assert course.goal_m == 3.0 and np.all(course.terrain().height_at(x, 0.3) == 0.0)


def test_paper_experiment_has_cushions_then_two_50_mm_steps_and_the_goal_at_2_5_m():
    course = load_course("paper_experiment")
    terrain = course.terrain()
    assert course.goal_m == course.length_m == 2.5
    rough = [s for s in course.segments if isinstance(s, RoughGround)]
    steps = [s for s in course.segments if isinstance(s, Steps)]
    assert len(rough) == 1 and rough[0].length_m == pytest.approx(0.6)
    assert rough[0].height_range_m[1] <= 0.012  # cushions about 10 mm: under the laser's resolution
    assert len(steps) == 1 and steps[0].rises_m == (0.05, -0.05)
    heights = terrain.height_at(np.linspace(1.5, 2.5, 201), 0.0)
    assert set(np.round(np.unique(heights), 6)) == {0.0, 0.05}
    assert terrain.height_at(course.goal_m, 0.0) == 0.0  # back on the floor at the goal


def test_paper_simulation_has_two_10_mm_bumps_500_mm_across():
    course = load_course("paper_simulation")
    (bumps,) = [s for s in course.segments if isinstance(s, Bumps)]
    assert len(bumps.positions_m) == 2 and bumps.height_m == 0.010 and bumps.diameter_m == 0.500
    terrain = course.terrain()
    assert terrain.height_at(1.0, 0.0) == pytest.approx(0.010)
    assert terrain.height_at([0.74, 1.26, 1.5], 0.0).tolist() == [0.0, 0.0, 0.0]


EVERY_KIND = Course(
    "every_kind",
    (
        Flat(0.4, friction=0.7),
        RoughGround(0.6, height_range_m=(0.005, 0.02), seed=4),
        Bumps(1.0, positions_m=(0.3, 0.7), height_m=0.02),
        Steps(rises_m=(0.05, -0.05), treads_m=(0.3, 0.3)),
        Slope(angle_rad=0.1, ramp_m=0.5, top_m=0.2, descend=True),
    ),
    goal_m=3.0,
    description="one of each",
)


@pytest.mark.parametrize("course", [EVERY_KIND] + [load_course(n) for n in bundled_courses()], ids=lambda c: c.name)
def test_toml_round_trip(course, tmp_path):
    path = tmp_path / "course.toml"
    course.to_toml(path)
    again = Course.from_toml(path)
    assert again == course
    np.testing.assert_array_equal(again.terrain().blocks, course.terrain().blocks)


@settings(max_examples=30, deadline=None)
@given(
    lengths=st.lists(st.floats(0.05, 2.0), min_size=1, max_size=4),
    rises=st.lists(st.floats(0.0, 0.1), min_size=1, max_size=3),
    seed=st.integers(0, 2**31),
)
def test_round_trip_of_generated_courses(tmp_path_factory, lengths, rises, seed):
    segments = [Flat(length) for length in lengths]
    segments += [Steps(tuple(rises), tuple([0.2] * len(rises))), RoughGround(1.0, seed=seed)]
    course = Course("generated", segments, goal_m=sum(s.length_m for s in segments))
    path = tmp_path_factory.mktemp("c") / "generated.toml"
    course.to_toml(path)
    assert Course.from_toml(path) == course


def _set(data, path, value):
    target = data
    for key in path[:-1]:
        target = target[key]
    if value is DELETE:
        del target[path[-1]]
    else:
        target[path[-1]] = value


DELETE = object()


@pytest.mark.parametrize(
    "path, value, key",
    [
        (("goal_m",), 5.0, "goal_m"),  # beyond the 3.8 m course
        (("goal_m",), "far", "goal_m"),
        (("name",), "", "name"),
        (("name",), DELETE, "name"),
        (("colour",), "red", "colour"),
        (("segments",), [], "segments"),
        (("segments", 0, "type"), "lava", "segments[0].type"),
        (("segments", 0, "length_m"), -1.0, "segments[0].length_m"),
        (("segments", 1, "height_range_m"), [0.02, 0.01], "segments[1].height_range_m"),
        (("segments", 1, "seed"), 1.5, "segments[1].seed"),
        (("segments", 1, "hieght_m"), 0.01, "hieght_m"),
        (("segments", 2, "positions_m"), [0.1], "segments[2].positions_m[0]"),
        (("segments", 3, "treads_m"), DELETE, "segments[3].treads_m"),
        (("segments", 3, "rises_m"), [-0.05, 0.05], "segments[3]"),  # below the floor
        (("segments", 4, "descend"), "yes", "segments[4].descend"),
        (("segments", 4, "angle_rad"), math.inf, "segments[4].angle_rad"),
    ],
)
def test_bad_values_are_refused_naming_the_key(tmp_path, path, value, key):
    data = copy.deepcopy(EVERY_KIND.to_dict())
    _set(data, path, value)
    with pytest.raises(InvalidCourseError, match=key.replace("[", r"\[").replace("]", r"\]")):
        Course.from_dict(data)


def test_file_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "bad"\ngoal_m = 1.0\n[[segments]]\ntype = "flat"\nlength_m = 0.5\n')
    with pytest.raises(InvalidCourseError, match=r"bad\.toml: goal_m"):
        load_course(path)
    path.write_text("name = ")
    with pytest.raises(InvalidCourseError, match="cannot read TOML"):
        load_course(path)


def test_load_course_by_path_and_unknown_names(tmp_path):
    path = tmp_path / "mine.toml"
    EVERY_KIND.to_toml(path)
    assert load_course(path) == load_course(str(path)) == EVERY_KIND
    with pytest.raises(InvalidCourseError, match="bundled courses are .*paper_experiment"):
        load_course("no_such_course")
