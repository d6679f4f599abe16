"""The shared argparse types: the values they take and the one-line refusals."""

from __future__ import annotations

import argparse

import pytest

from uavmulti.arg_types import non_negative_int, positive_float, positive_int


@pytest.mark.parametrize(
    ("fn", "text", "value"),
    [
        (positive_int, "1", 1),
        (positive_int, "40000", 40000),
        (non_negative_int, "0", 0),
        (non_negative_int, "7", 7),
        (positive_float, "0.5", 0.5),
        (positive_float, "3", 3.0),
    ],
)
def test_good_values(fn, text, value):
    assert fn(text) == value


@pytest.mark.parametrize(
    ("fn", "text", "message"),
    [
        (positive_int, "0", "expected a positive integer, got 0"),
        (positive_int, "-3", "expected a positive integer, got -3"),
        (positive_int, "two", "expected a positive integer, got 'two'"),
        (positive_int, "1.5", "expected a positive integer, got '1.5'"),
        (non_negative_int, "-1", "expected a non-negative integer, got -1"),
        (non_negative_int, "x", "expected a non-negative integer, got 'x'"),
        (positive_float, "0", "expected a positive number, got '0'"),
        (positive_float, "nan", "expected a positive number, got 'nan'"),
        (positive_float, "inf", "expected a positive number, got 'inf'"),
        (positive_float, "-2", "expected a positive number, got '-2'"),
    ],
)
def test_bad_values_are_refused_in_one_line(fn, text, message):
    with pytest.raises(argparse.ArgumentTypeError) as e:
        fn(text)
    assert str(e.value) == message


def test_the_sweep_parser_refuses_with_the_shared_type(tmp_path, capsys):
    from uavmulti.cli.app import main

    assert main(["sweep", "s.yaml", "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "--workers: expected a positive integer, got 0" in err
