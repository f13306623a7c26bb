"""The planner's checks of its measured inputs against its clock (ROS-free)."""
from ramp_planner.inputs import StampStatus, check_order, check_stamp

WALL = 1.797e9  # a wall-clock time, s


def never(): raise AssertionError("asked whether /clock is published on an agreeing stamp")  # noqa: E704


def test_a_stamp_on_the_planners_clock_passes_without_asking_the_graph():
    assert check_stamp(84.2, 84.25, 2.0, True, never).ok
    assert check_stamp(WALL, WALL + 1.9, 2.0, False, never).ok


def test_simulation_stamps_against_wall_time_name_use_sim_time():
    v = check_stamp(84.2, WALL, 2.0, False, lambda: True)
    assert v.status is StampStatus.OFF_CLOCK
    assert "84.200" in v.reason and f"{WALL:.3f}" in v.reason
    assert "-p use_sim_time:=true" in v.reason and "wall clock" in v.reason


def test_wall_stamps_against_simulation_time_name_use_sim_time():
    v = check_stamp(WALL, 84.2, 2.0, True, lambda: True)
    assert v.status is StampStatus.OFF_CLOCK and "use_sim_time:=false" in v.reason
    assert "simulation clock" in v.reason


def test_a_stamp_off_a_clock_that_no_simulator_owns_says_the_clocks_must_agree():
    v = check_stamp(WALL - 30.0, WALL, 2.0, False, lambda: False)
    assert v.status is StampStatus.OFF_CLOCK and "must be one clock" in v.reason


def test_simulation_time_before_the_first_clock_is_a_wait_not_a_mismatch():
    v = check_stamp(3.0, 0.0, 2.0, True, never)
    assert v.status is StampStatus.NO_CLOCK and "/clock" in v.reason


def test_a_stamp_older_than_the_one_before_is_refused():
    assert check_order(5.0, None).ok and check_order(5.0, 5.0).ok and check_order(5.1, 5.0).ok
    v = check_order(4.9, 5.0)
    assert v.status is StampStatus.BACKWARDS and "4.900" in v.reason and "5.000" in v.reason
