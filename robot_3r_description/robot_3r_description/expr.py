"""Safe parsing of angle expressions such as ``np.pi/6`` or ``5pi/12`` given on a command line.

The lab manual passes joint angles as little Python expressions (``--config np.pi/6 2*np.pi/5``,
``--qstart " -np.pi/6"``).  The original scripts handed that text to ``eval``, which lets a command
line reach any numpy attribute.  Here a small tokenizer and a recursive-descent parser accept
arithmetic on numbers and the constant pi and nothing else: no names, attributes, calls, indexing or
strings.  Nothing is ever evaluated as Python.

Grammar (the same precedence and associativity as Python's arithmetic)::

    expression := term (("+" | "-") term)*
    term       := unary (("*" | "/") unary | implicit)*      implicit: a number directly before pi or "("
    unary      := ("+" | "-") unary | power
    power      := atom (("**" | "^") unary)?                   right-associative, binds tighter than a
    atom       := NUMBER | PI | "(" expression ")"             unary minus on its left: -2**2 == -4

``PI`` is any of ``pi``, ``Pi``, ``PI``, ``π``, ``np.pi``, ``numpy.pi``, ``math.pi``.  ``^`` is read as a
power (as the original normaliser did).  The Unicode minus sign ``−`` counts as ``-``.  Leading and
trailing white space is ignored, so the manual's quoted ``" -np.pi/4"`` works.

Numbers are ASCII only: ``0-9``, ``.``, ``e``.  Python's ``float()`` (and the digit class of a regular
expression) also accept other scripts' digits, e.g. the full-width ``１２`` or Arabic-Indic ``١٢``;
those are refused with a message saying so, because a digit that looks like another is not what a
user meant to type.  The only non-ASCII characters accepted are ``π`` and ``−``.
"""

from __future__ import annotations

import argparse
import math
import re
from dataclasses import dataclass

__all__ = [
    "AngleExpressionError",
    "ACCEPTED_FORMS",
    "parse_angle",
    "angle_type",
    "shield_negative_angles",
]

#: Shown in every rejection so that the user sees what to type instead.
ACCEPTED_FORMS = (
    "accepted forms: plain numbers (0.5, -1.2, 1e-3), pi/3, π/3, 5pi/12, np.pi/6, 2*np.pi/5, "
    "' -np.pi/4' (quoted, leading space); only numbers, pi, + - * / ** ^ and parentheses"
)

# Input longer than this is refused before tokenizing: no angle needs it and it bounds the work.
MAX_LENGTH = 200
# Bound on nested parentheses / unary signs, so deep nesting is an error and not a RecursionError.
MAX_DEPTH = 50


class AngleExpressionError(ValueError):
    """Raised for any text that is not an accepted angle expression (the message is one line)."""


@dataclass(frozen=True)
class _Token:
    kind: str  # "num", "pi", "op", "(", ")", "end"
    text: str
    value: float = 0.0
    pos: int = 0


# Order matters: the pi spellings before the generic name check, "**" before "*".
_NUMBER = re.compile(r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_PI = re.compile(r"(?:(?:np|numpy|math)\.)?(?:pi|Pi|PI)(?![A-Za-z0-9_])|π")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_.]*")
_OPERATORS = ("**", "+", "-", "*", "/", "^", "(", ")")


def _fail(text: str, reason: str) -> AngleExpressionError:
    return AngleExpressionError(f"invalid angle expression {text!r}: {reason}; {ACCEPTED_FORMS}")


def _tokenize(text: str) -> list[_Token]:
    """Split ``text`` into number, pi, operator and parenthesis tokens; anything else is an error."""
    tokens: list[_Token] = []
    pos = 0
    while pos < len(text):
        char = text[pos]
        if char in " \t\r\n\f\v":
            pos += 1
            continue
        if not char.isascii() and char not in "π":
            if char.isnumeric():  # full-width, superscript, other scripts' digits
                raise _fail(text, f"non-ASCII digit {char!r} (U+{ord(char):04X}) at position {pos}; "
                                  "write numbers with the ASCII digits 0-9")
            raise _fail(text, f"non-ASCII character {char!r} (U+{ord(char):04X}) at position {pos} "
                              "(only ASCII, π and − are accepted)")
        number = _NUMBER.match(text, pos)
        if number:
            tokens.append(_Token("num", number.group(), float(number.group()), pos))
            pos = number.end()
            continue
        pi_match = _PI.match(text, pos)
        if pi_match:
            tokens.append(_Token("pi", pi_match.group(), math.pi, pos))
            pos = pi_match.end()
            continue
        name = _NAME.match(text, pos)
        if name:
            raise _fail(text, f"name {name.group()!r} is not allowed (only pi)")
        for operator in _OPERATORS:
            if text.startswith(operator, pos):
                kind = operator if operator in "()" else "op"
                tokens.append(_Token(kind, "**" if operator == "^" else operator, 0.0, pos))
                pos += len(operator)
                break
        else:
            raise _fail(text, f"unexpected character {char!r} at position {pos}")
    tokens.append(_Token("end", "", 0.0, len(text)))
    return tokens


class _Parser:
    """Recursive-descent parser that computes the value while it reads (floats only)."""

    def __init__(self, text: str, tokens: list[_Token]) -> None:
        self.text = text
        self.tokens = tokens
        self.index = 0
        self.depth = 0

    def peek(self) -> _Token:
        return self.tokens[self.index]

    def take(self) -> _Token:
        token = self.tokens[self.index]
        self.index += 1
        return token

    def descend(self) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise _fail(self.text, f"nested deeper than {MAX_DEPTH} levels")

    def finite(self, value: float) -> float:
        # Every intermediate result must stay finite: 1e200*1e200 is refused, not carried as inf.
        if not math.isfinite(value):
            raise _fail(self.text, "value too large")
        return value

    def expression(self) -> float:
        value = self.term()
        while self.peek().kind == "op" and self.peek().text in "+-":
            operator = self.take().text
            right = self.term()
            value = self.finite(value + right if operator == "+" else value - right)
        return value

    def term(self) -> float:
        value = self.unary()
        while True:
            token = self.peek()
            if token.kind == "op" and token.text in ("*", "/"):
                self.take()
                right = self.unary()
                if token.text == "*":
                    value = self.finite(value * right)
                elif right == 0.0:
                    raise _fail(self.text, "division by zero")
                else:
                    value = self.finite(value / right)
            elif token.kind in ("pi", "(") and self.tokens[self.index - 1].kind == "num":
                # "5pi/12" and "2(pi/3)": a number written directly before pi or "(" multiplies it.
                value = self.finite(value * self.unary())
            else:
                return value

    def unary(self) -> float:
        token = self.peek()
        if token.kind == "op" and token.text in "+-":
            self.take()
            self.descend()
            operand = self.unary()
            self.depth -= 1
            return -operand if token.text == "-" else operand
        return self.power()

    def power(self) -> float:
        base = self.atom()
        if self.peek().kind == "op" and self.peek().text == "**":
            self.take()
            self.descend()
            exponent = self.unary()
            self.depth -= 1
            if base == 0.0 and exponent < 0.0:
                raise _fail(self.text, "zero raised to a negative power")
            if base < 0.0 and not float(exponent).is_integer():
                raise _fail(self.text, "negative number raised to a fractional power")
            try:
                return self.finite(math.pow(base, exponent))
            except OverflowError:
                raise _fail(self.text, "value too large") from None
        return base

    def atom(self) -> float:
        token = self.take()
        if token.kind in ("num", "pi"):
            return self.finite(token.value)
        if token.kind == "(":
            self.descend()
            value = self.expression()
            self.depth -= 1
            if self.take().kind != ")":
                raise _fail(self.text, "missing ')'")
            return value
        if token.kind == "end":
            raise _fail(self.text, "expression ends too early")
        raise _fail(self.text, f"unexpected {token.text!r} at position {token.pos}")


def parse_angle(text: str) -> float:
    """Return the value (radians) of an angle expression such as ``np.pi/6``, ``5pi/12`` or ``-0.3``.

    Raises :class:`AngleExpressionError` (a ``ValueError``) with a one-line message listing the
    accepted forms for anything else, including non-finite results and over-long input.
    """
    if not isinstance(text, str):
        raise AngleExpressionError(f"angle expression must be text, got {type(text).__name__}; {ACCEPTED_FORMS}")
    if len(text) > MAX_LENGTH:
        raise _fail(text[:40] + "...", f"longer than {MAX_LENGTH} characters")
    normalised = text.replace("\u2212", "-")  # Unicode minus sign, as typed from PDFs
    if not normalised.strip():
        raise _fail(text, "empty")
    parser = _Parser(text, _tokenize(normalised))
    value = parser.expression()
    trailing = parser.peek()
    if trailing.kind != "end":
        raise _fail(text, f"unexpected {trailing.text!r} at position {trailing.pos}")
    if not math.isfinite(value):
        raise _fail(text, "value is not finite")
    return float(value)


def angle_type(text: str) -> float:
    """``argparse`` ``type=`` callable: like :func:`parse_angle`, but reports through argparse.

    argparse turns the ``ArgumentTypeError`` into ``prog: error: argument --x: <message>`` and exit code 2.
    """
    try:
        return parse_angle(text)
    except AngleExpressionError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


_LOOKS_NEGATIVE_ANGLE = re.compile(r"^[-\u2212][^-0-9.]")


def shield_negative_angles(argv: list[str]) -> list[str]:
    """Return ``argv`` with unquoted negative angle expressions (``-np.pi/2``) made safe for argparse.

    argparse reads ``-np.pi/2`` as an unknown option.  The manual works around this by quoting with a
    leading space (``" -np.pi/2"``); this helper does the same for the user: every argument that starts
    with a single minus, is not an option (no letter-only short flag such as ``-h``), and parses as an
    angle gets a leading space.  Plain negative numbers need nothing: argparse accepts them already.
    """
    shielded = []
    for argument in argv:
        if _LOOKS_NEGATIVE_ANGLE.match(argument) and not re.fullmatch(r"-[A-Za-z]", argument):
            try:
                parse_angle(argument)
            except AngleExpressionError:
                pass
            else:
                argument = " " + argument
        shielded.append(argument)
    return shielded
