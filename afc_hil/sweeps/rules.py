"""Success rules of a sweep file: small boolean expressions over a point's metrics.

    keeps_balance = "balanced == true and saturated_fraction <= 0.05"
    tracks = "abs(steady_state_error) < 0.01 or not all_finite == 1"

The grammar (parsed here, never handed to ``eval``)::

    rule    := or
    or      := and ("or" and)*
    and     := not ("and" not)*
    not     := "not" not | compare
    compare := sum [("==" | "!=" | "<" | "<=" | ">" | ">=") sum]
    sum     := product (("+" | "-") product)*
    product := unary (("*" | "/") unary)*
    unary   := "-" unary | atom
    atom    := number | "true" | "false" | "nan" | name | "abs" "(" sum ")" | "(" rule ")"

A name is a metric of the run or a column of the point (an axis, ``seed``); ``true`` is 1.
A rule whose metric is missing from a run does not hold (its verdict is False); a point
that stopped with an error has no verdict (None). NaN compares unequal to everything, so a
metric that is NaN fails ``<=`` and ``>=`` alike.
"""

from __future__ import annotations

import math
import operator
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from afc_hil.registry import Registry


class RuleError(ValueError):
    """A rule that does not parse: one line naming the rule and the place."""


class MissingName(LookupError):
    """A name the rule reads is not among the run's metrics or columns."""


_TOKEN = re.compile(r"\s*(?:(\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)|([A-Za-z_][A-Za-z0-9_]*)"
                    r"|(==|!=|<=|>=|[<>()+\-*/]))")
_KEYWORDS = ("and", "or", "not", "true", "false", "nan", "abs")
_CONSTANTS = {"true": 1.0, "false": 0.0, "nan": math.nan}
COMPARE: Registry[Callable[[float, float], bool]] = Registry("comparison")
for _sym, _fn in (("==", operator.eq), ("!=", operator.ne), ("<", operator.lt), ("<=", operator.le),
                  (">", operator.gt), (">=", operator.ge)):
    COMPARE.register(_sym)(_fn)
ARITHMETIC: Registry[Callable[[float, float], float]] = Registry("arithmetic operator")
for _sym, _fn in (("+", operator.add), ("-", operator.sub), ("*", operator.mul), ("/", operator.truediv)):
    ARITHMETIC.register(_sym)(_fn)


# ------------------------------------------------------------------------------------ nodes
@dataclass(frozen=True)
class Const:
    value: float

    def evaluate(self, env: Mapping[str, object]) -> float:
        return self.value


@dataclass(frozen=True)
class Name:
    name: str

    def evaluate(self, env: Mapping[str, object]) -> float:
        if self.name not in env:
            raise MissingName(self.name)
        value = env[self.name]
        return math.nan if value is None else float(value)


@dataclass(frozen=True)
class Neg:
    operand: object

    def evaluate(self, env):
        return -self.operand.evaluate(env)


@dataclass(frozen=True)
class Abs:
    operand: object

    def evaluate(self, env):
        return abs(self.operand.evaluate(env))


@dataclass(frozen=True)
class Binary:
    symbol: str
    left: object
    right: object

    def evaluate(self, env):
        left, right = self.left.evaluate(env), self.right.evaluate(env)
        if self.symbol == "/" and right == 0:
            return math.nan
        return ARITHMETIC.get(self.symbol)(left, right)


@dataclass(frozen=True)
class Compare:
    symbol: str
    left: object
    right: object

    def evaluate(self, env):
        return COMPARE.get(self.symbol)(self.left.evaluate(env), self.right.evaluate(env))


@dataclass(frozen=True)
class Logic:
    """``and`` / ``or`` over two operands, short-circuit."""

    symbol: str
    left: object
    right: object

    def evaluate(self, env):
        left = bool(self.left.evaluate(env))
        if self.symbol == "and":
            return left and bool(self.right.evaluate(env))
        return left or bool(self.right.evaluate(env))


@dataclass(frozen=True)
class Not:
    operand: object

    def evaluate(self, env):
        return not bool(self.operand.evaluate(env))


# ------------------------------------------------------------------------------------ parser
def _tokens(text: str, name: str) -> list[str]:
    out, pos = [], 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None or m.end() == pos:
            raise RuleError(f"rule {name!r}: cannot read {text[pos:].strip()[:20]!r} (at character {pos + 1})")
        out.append(m.group(m.lastindex))
        pos = m.end()
    return out


class _Parser:
    def __init__(self, tokens: list[str], name: str) -> None:
        self.tokens, self.i, self.name = tokens, 0, name

    def peek(self) -> str | None:
        return self.tokens[self.i] if self.i < len(self.tokens) else None

    def take(self, expected: str | None = None) -> str:
        token = self.peek()
        if token is None or (expected is not None and token != expected):
            got = "the end" if token is None else repr(token)
            raise RuleError(f"rule {self.name!r}: expected {expected or 'a value'!r}, got {got}")
        self.i += 1
        return token

    def rule(self):
        node = self.conjunction()
        while self.peek() == "or":
            self.take()
            node = Logic("or", node, self.conjunction())
        return node

    def conjunction(self):
        node = self.negation()
        while self.peek() == "and":
            self.take()
            node = Logic("and", node, self.negation())
        return node

    def negation(self):
        if self.peek() == "not":
            self.take()
            return Not(self.negation())
        return self.comparison()

    def comparison(self):
        node = self.sum()
        if self.peek() in COMPARE:
            symbol = self.take()
            node = Compare(symbol, node, self.sum())
        return node

    def sum(self):
        node = self.product()
        while self.peek() in ("+", "-"):
            symbol = self.take()
            node = Binary(symbol, node, self.product())
        return node

    def product(self):
        node = self.unary()
        while self.peek() in ("*", "/"):
            symbol = self.take()
            node = Binary(symbol, node, self.unary())
        return node

    def unary(self):
        if self.peek() == "-":
            self.take()
            return Neg(self.unary())
        return self.atom()

    def atom(self):
        token = self.take()
        if token == "(":
            node = self.rule()
            self.take(")")
            return node
        if token == "abs":
            self.take("(")
            node = Abs(self.sum())
            self.take(")")
            return node
        if token in _CONSTANTS:
            return Const(_CONSTANTS[token])
        if token[0].isdigit() or token[0] == ".":
            return Const(float(token))
        if token in _KEYWORDS or not (token[0].isalpha() or token[0] == "_"):
            raise RuleError(f"rule {self.name!r}: unexpected {token!r}")
        return Name(token)


@dataclass(frozen=True)
class Rule:
    """A parsed success rule: ``name``, its ``text`` and its expression tree."""

    name: str
    text: str
    tree: object

    def verdict(self, env: Mapping[str, object]) -> bool:
        """Whether the rule holds for a run's metrics and columns (False if a name is missing)."""
        try:
            return bool(self.tree.evaluate(env))
        except MissingName:
            return False


def parse_rule(name: str, text: str) -> Rule:
    """Parse ``text`` (the grammar of the module docstring).

    Raises
    ------
    RuleError
        One line naming the rule and what could not be read.
    """
    if not isinstance(text, str) or not text.strip():
        raise RuleError(f"rule {name!r} must be a non-empty string, got {text!r}")
    parser = _Parser(_tokens(text, name), name)
    tree = parser.rule()
    if parser.peek() is not None:
        raise RuleError(f"rule {name!r}: unexpected {parser.peek()!r} after a complete rule")
    return Rule(name, text, tree)


__all__ = ["Rule", "RuleError", "parse_rule"]
