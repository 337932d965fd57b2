"""Safe angle expressions: the manual's forms, rejections, and property tests against Python's own parser.

The reference value of a generated expression comes from Python's ``ast`` (parsing only, never
evaluation of code): the tree is walked here with float arithmetic, so precedence and associativity
are Python's and not a copy of the parser under test.
"""

import argparse
import ast
import math
import operator
import sys

import pytest
from hypothesis import given, settings, strategies as st

from robot_3r_description.expr import (
    AngleExpressionError,
    angle_type,
    parse_angle,
    shield_negative_angles,
)

PI = math.pi


@pytest.mark.parametrize(
    "text, expected",
    [
        ("np.pi/6", PI / 6),
        ("2*np.pi/5", 2 * PI / 5),
        (" -np.pi/4", -PI / 4),
        ("-np.pi/2", -PI / 2),
        ("5*np.pi/12", 5 * PI / 12),
        ("5pi/12", 5 * PI / 12),
        ("pi/3", PI / 3),
        ("π/3", PI / 3),
        ("−π/2", -PI / 2),
        (" -2*np.pi/5", -2 * PI / 5),
        ("PI/4", PI / 4),
        ("numpy.pi", PI),
        ("0.5", 0.5),
        ("-1.2", -1.2),
        ("1e-3", 1e-3),
        ("-2**2", -4.0),
        ("2**-1", 0.5),
        ("2^3", 8.0),
        ("2**3**2", 512.0),
        ("(1+2)*3", 9.0),
        ("1-2-3", -4.0),
        ("8/4/2", 1.0),
    ],
)
def test_manual_and_arithmetic_forms(text, expected):
    assert parse_angle(text) == pytest.approx(expected, rel=1e-15, abs=1e-15)


@pytest.mark.parametrize(
    "text, reason",
    [
        ("__import__('os')", "name '__import__'"),
        ("np.sin(1)", "name 'np.sin'"),
        ("np.pie", "name 'np.pie'"),
        ("pi.real", "unexpected character '.'"),
        ("1/0", "division by zero"),
        ("(-8)**(1/3)", "fractional power"),
        ("", "empty"),
        ("   ", "empty"),
        ("((1", "missing ')'"),
        ("1 2", "unexpected '2'"),
        ("pi pi", "unexpected 'pi'"),
        ("1e400", "too large"),
        ("10**10**10", "too large"),
        ("1e200*1e200", "too large"),
        ("0**-1", "zero raised"),
        ("(" * 60 + "1" + ")" * 60, "nested deeper"),
        ("1+" * 150 + "1", "longer than 200"),
        ("[1]", "unexpected character '['"),
        ("'1'", "unexpected character"),
        ("1;2", "unexpected character ';'"),
        ("\uff11\uff12", "non-ASCII digit '\uff11' (U+FF11) at position 0; write numbers with the ASCII digits 0-9"),
        ("pi/\uff13", "non-ASCII digit '\uff13' (U+FF13) at position 3"),
        ("1\u0662", "non-ASCII digit '\u0662' (U+0662) at position 1"),
        ("2\u00b2", "non-ASCII digit"),
        ("\u3000 1", "non-ASCII character '\\u3000' (U+3000) at position 0 (only ASCII, π and − are accepted)"),
    ],
)
def test_rejections_name_the_reason_and_the_accepted_forms(text, reason):
    with pytest.raises(AngleExpressionError) as info:
        parse_angle(text)
    message = str(info.value)
    assert reason in message
    assert "accepted forms" in message and "np.pi/6" in message
    assert "\n" not in message


def test_error_type_is_a_value_error_and_angle_type_speaks_argparse():
    assert issubclass(AngleExpressionError, ValueError)
    parser = argparse.ArgumentParser(prog="demo")
    parser.add_argument("--config", type=angle_type, nargs=2)
    assert parser.parse_args(["--config", "np.pi/6", " -np.pi/4"]).config == [PI / 6, -PI / 4]
    with pytest.raises(SystemExit) as info:
        parser.parse_args(["--config", "np.pi/6", "os.system"])
    assert info.value.code == 2


def test_non_text_is_rejected():
    for value in (None, 1.0, b"pi"):
        with pytest.raises(AngleExpressionError):
            parse_angle(value)


def test_shield_negative_angles_only_touches_angle_expressions():
    argv = ["--config", "-np.pi/2", "-pi/3", "-1.5", "-h", "--verbose", "-abc", "x"]
    assert shield_negative_angles(argv) == ["--config", " -np.pi/2", " -pi/3", "-1.5", "-h", "--verbose", "-abc", "x"]


# ---------------------------------------------------------------- property tests

_PI_SPELLINGS = ["pi", "Pi", "PI", "π", "np.pi", "numpy.pi", "math.pi"]


@st.composite
def _number(draw):
    kind = draw(st.sampled_from(["int", "float", "sci", "pi", "implicit"]))
    if kind == "int":
        text = str(draw(st.integers(0, 1000)))
        return text, text
    if kind == "float":
        value = draw(st.floats(0, 1e3, allow_nan=False, allow_infinity=False))
        return repr(value), repr(value)
    if kind == "sci":
        mantissa = draw(st.integers(1, 99))
        exponent = draw(st.integers(-20, 20))
        text = f"{mantissa}e{exponent}"
        return text, text
    spelling = draw(st.sampled_from(_PI_SPELLINGS))
    if kind == "pi":
        return spelling, "pi"
    factor = draw(st.integers(1, 12))  # "5pi" means 5*pi
    return f"{factor}{spelling}", f"{factor}*pi"


@st.composite
def _expression(draw, depth=0):
    """Return (text for parse_angle, the same expression in Python syntax)."""
    operands = draw(st.integers(1, 3 if depth < 2 else 1))
    ours, python = [], []
    for index in range(operands):
        if index:
            op = draw(st.sampled_from(["+", "-", "*", "/", "**", "^"]))
            ours.append(draw(st.sampled_from(["", " "])) + op + draw(st.sampled_from(["", " "])))
            python.append("**" if op == "^" else op)
        sign = draw(st.sampled_from(["", "", "-", "+", "−"]))
        ours.append(sign)
        python.append("-" if sign == "−" else sign)
        if depth < 2 and draw(st.booleans()):
            inner_ours, inner_python = draw(_expression(depth + 1))
            ours.append(f"({inner_ours})")
            python.append(f"({inner_python})")
        else:
            number_ours, number_python = draw(_number())
            ours.append(number_ours)
            python.append(number_python)
    return "".join(ours), "".join(python)


class _Invalid(Exception):
    pass


_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
           ast.Pow: operator.pow}


def _python_value(node):
    """Float value of a parsed arithmetic tree, computed with Python's own float operators."""
    if isinstance(node, ast.Expression):
        return _python_value(node.body)
    if isinstance(node, ast.Constant):
        value = float(node.value)
    elif isinstance(node, ast.Name) and node.id == "pi":
        value = math.pi
    elif isinstance(node, ast.UnaryOp):
        operand = _python_value(node.operand)
        value = -operand if isinstance(node.op, ast.USub) else +operand
    elif isinstance(node, ast.BinOp):
        left, right = _python_value(node.left), _python_value(node.right)
        try:
            value = _BINARY[type(node.op)](left, right)
        except (ZeroDivisionError, OverflowError):
            raise _Invalid from None
    else:  # pragma: no cover - the generator only builds the nodes above
        raise AssertionError(ast.dump(node))
    if isinstance(value, complex) or not math.isfinite(value):
        raise _Invalid
    return value


@settings(max_examples=400, deadline=None)
@given(_expression())
def test_agrees_with_python_arithmetic(pair):
    ours, python = pair
    try:
        expected = _python_value(ast.parse(python, mode="eval"))
    except _Invalid:
        with pytest.raises(AngleExpressionError):
            parse_angle(ours)
        return
    assert parse_angle(ours) == pytest.approx(expected, rel=1e-12, abs=1e-300)


_PROBE_EVENTS = ("exec", "compile", "import", "os.system", "open", "subprocess.Popen", "os.exec", "os.spawn")
_audit_state = {"armed": False, "events": []}


def _audit(event, _args):
    if _audit_state["armed"] and event.startswith(_PROBE_EVENTS):
        _audit_state["events"].append(event)


def _install_audit_hook():
    # Audit hooks cannot be removed: install one per process, on first use, recording only while armed.
    if not _audit_state.get("installed"):
        sys.addaudithook(_audit)
        _audit_state["installed"] = True


def _parse_watched(text):
    _install_audit_hook()
    _audit_state["armed"] = True
    try:
        return parse_angle(text)
    finally:
        _audit_state["armed"] = False


_HOSTILE = st.text(alphabet="_()[]{}.,'\"; :=+-*/^%@!~<>|&abcdefgilmnoprstuvxyπ0123456789\\\n\t", max_size=60)


@settings(max_examples=500, deadline=None)
@given(st.one_of(st.text(max_size=80), _HOSTILE, _expression().map(lambda pair: pair[0])))
def test_never_executes_code_and_raises_only_its_own_error(text):
    _audit_state["events"].clear()
    try:
        value = _parse_watched(text)
    except AngleExpressionError as error:
        assert "\n" not in str(error)
    else:
        assert isinstance(value, float) and math.isfinite(value)
    assert _audit_state["events"] == []


def test_payloads_leave_no_trace(tmp_path):
    marker = tmp_path / "pwned"
    payloads = [
        f"__import__('pathlib').Path('{marker}').touch()",
        f"open('{marker}', 'w')",
        f"np.os.system('touch {marker}')",
        "exec('1')",
        "pi.__class__",
        "().__class__.__base__",
        "lambda: 0",
    ]
    _audit_state["events"].clear()
    for payload in payloads:
        with pytest.raises(AngleExpressionError):
            _parse_watched(payload)
    assert not marker.exists()
    assert _audit_state["events"] == []


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet=st.characters(categories=("Nd", "No", "Nl")).filter(lambda c: not c.isascii()),
               min_size=1, max_size=4))
def test_digits_of_other_scripts_are_never_numbers(digits):
    """float('\uff11\uff12') == 12.0 in Python; the parser must not follow it (ASCII digits only)."""
    for text in (digits, "1" + digits, "pi/" + digits, digits + "pi"):
        with pytest.raises(AngleExpressionError, match="non-ASCII"):
            parse_angle(text)
