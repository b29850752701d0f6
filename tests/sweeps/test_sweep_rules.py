"""Success rules: parsed by our own grammar (never ``eval``), evaluated over a run's metrics."""

from __future__ import annotations

import math

import pytest

from afc_hil.sweeps.rules import RuleError, parse_rule


def test_the_rules_evaluate_as_written():
    rule = parse_rule("keeps", "balanced == true and saturated_fraction <= 0.05")
    assert rule.verdict({"balanced": 1.0, "saturated_fraction": 0.05}) is True
    assert rule.verdict({"balanced": 1.0, "saturated_fraction": 0.0501}) is False
    assert rule.verdict({"balanced": 0.0, "saturated_fraction": 0.0}) is False
    arithmetic = parse_rule("a", "abs(x - 2 * y) / 4 < 1 or not (z >= -1.5e0)")
    for x, y, z in [(1.0, 3.0, 0.0), (9.0, 1.0, -2.0), (3.0, 0.0, 5.0), (-2.0, 0.5, -1.5)]:
        assert arithmetic.verdict({"x": x, "y": y, "z": z}) is (abs(x - 2 * y) / 4 < 1 or not z >= -1.5)


def test_precedence_not_binds_tighter_than_and_tighter_than_or():
    rule = parse_rule("p", "not a == 1 and b == 1 or c == 1")
    for a in (0.0, 1.0):
        for b in (0.0, 1.0):
            for c in (0.0, 1.0):
                assert rule.verdict({"a": a, "b": b, "c": c}) is (((not a == 1) and b == 1) or c == 1)


def test_a_missing_metric_or_nan_does_not_hold():
    rule = parse_rule("r", "max_abs_u <= 5")
    assert rule.verdict({}) is False
    assert rule.verdict({"max_abs_u": math.nan}) is False
    assert parse_rule("r", "max_abs_u >= 5").verdict({"max_abs_u": math.nan}) is False


@pytest.mark.parametrize("text, where", [
    ("__import__('os').system('true')", "'"),
    ("balanced ==", "the end"),
    ("a <= 1 b", "'b'"),
    ("(a < 1", "')'"),
    ("a and", "the end"),
    ("a ; b", ";"),
])
def test_a_malformed_rule_is_one_line_naming_the_rule(text, where):
    with pytest.raises(RuleError) as info:
        parse_rule("mine", text)
    message = str(info.value)
    assert "\n" not in message and "'mine'" in message and where in message
