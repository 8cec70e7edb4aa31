"""Numbers a person reads: three significant digits with the SI prefix that puts the shown
number in [1, 1000), read back to the value within the rounding; times to the grid's step."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from ballast.output.labels import format_time, format_value, with_prefix

FACTORS = {"G": 1e9, "M": 1e6, "k": 1e3, "": 1.0, "m": 1e-3, "µ": 1e-6, "n": 1e-9, "p": 1e-12}


def _read_back(text: str, unit: str) -> tuple[float, float]:
    number, shown_unit = text.split(" ")
    prefix = shown_unit.removesuffix(unit)
    return float(number) * FACTORS[prefix], float(number)


@given(st.floats(min_value=1e-11, max_value=1e11) | st.floats(min_value=-1e11, max_value=-1e-11))
def test_a_prefixed_number_reads_back_to_the_value_within_three_digits(value):
    text = with_prefix(value, "rad")
    back, shown = _read_back(text, "rad")
    assert math.isclose(back, value, rel_tol=5e-3), (value, text)
    assert 1.0 <= abs(shown) < 1000.0, text


def test_the_issue_s_example_and_the_rounding_edges():
    assert format_value("joint_tracking_rms", 4.42e-06) == "4.42 µrad"
    assert with_prefix(0.9996e-3, "m") == "1.00 mm"  # rounded first, not "1000 µm"
    assert with_prefix(0.0, "m") == "0 m"


def test_a_span_time_shows_the_decimals_its_step_resolves():
    assert format_time(5.08, 0.01) == "5.08"
    assert format_time(5.0833, 0.001) == "5.083"
    assert format_time(2.0, 0.1) == "2.0"


def test_a_step_that_is_not_a_power_of_ten_shows_every_sample_apart():
    """Every sample of a 0.25 s or 25 ms grid reads differently (0.75, not 0.8), and a step
    that is not positive and finite reads with three decimals."""
    for dt in (0.25, 0.025, 0.002, 1e-7):
        shown = [format_time(k * dt, dt) for k in range(40)]
        assert len(set(shown)) == 40, (dt, shown)
    assert format_time(1.0, float("inf")) == "1.000" and format_time(1.0, 0.0) == "1.000"


def test_not_a_number_and_minus_zero_read_as_a_person_expects():
    assert with_prefix(-0.0, "m") == "0 m"
    assert with_prefix(float("inf"), "m") == "—" and with_prefix(float("nan"), "m") == "—"
