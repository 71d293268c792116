"""The shared argument types refuse what is outside their range, naming it, and accept the rest."""

import argparse
import math

import pytest

from him.cli.argtypes import integer, number


def test_integer_range_and_message():
    seed = integer("an integer seed", 0, 2**31 - 1)
    assert seed("0") == 0 and seed("2147483647") == 2**31 - 1
    for bad in ("-1", "2147483648", "1.5", "x", ""):
        with pytest.raises(
            argparse.ArgumentTypeError, match=rf"expected an integer seed in 0–2147483647, got '{bad}'"
        ):
            seed(bad)
    assert integer("an integer", 1)("7") == 7
    with pytest.raises(argparse.ArgumentTypeError, match="expected an integer ≥ 1, got '0'"):
        integer("an integer", 1)("0")


def test_number_refuses_non_finite_and_open_bounds():
    rate = number("a sampling rate", 0, unit="Hz", lo_open=True)
    assert rate("200") == 200.0 and rate("0.5") == 0.5
    for bad in ("0", "-3", "inf", "nan", "fast"):
        with pytest.raises(
            argparse.ArgumentTypeError, match=rf"expected a sampling rate > 0 Hz, got '{bad}'"
        ):
            rate(bad)
    settle = number("a number of seconds", 0, 5)
    assert settle("0") == 0.0 and settle("5") == 5.0 and math.isclose(settle("2.5"), 2.5)
    with pytest.raises(argparse.ArgumentTypeError, match=r"expected a number of seconds in 0–5, got '5\.1'"):
        settle("5.1")
