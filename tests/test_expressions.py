"""Formulas in case files are data: a whitelist reads them, nothing in them runs."""

import numpy as np
import pytest
import sympy

import aeroelastic as ae
from aeroelastic.casefiles.loader import load_case
from aeroelastic.components import PrescribedMotion, SymbolicComponent, SymbolicSpring
from aeroelastic.model.expressions import T, expression, time_expression


def payloads(target):
    """Formulas that would run a shell command writing ``target`` if they were evaluated as Python."""
    cmd = f"id > {target}"
    return [
        f"__import__('os').system('{cmd}') or 800*s",
        f"s + __import__('os').system('{cmd}')",
        f"().__class__.__bases__[0].__subclasses__()[0]('{cmd}')",
        f"(lambda: __import__('subprocess').call('{cmd}', shell=True))()",
        f"[__import__('os').system('{cmd}') for _ in [1]][0] + s",
        f"exec(\"__import__('os').system('{cmd}')\")",
        f"eval('__import__(\"os\").system(\"{cmd}\")')",
        f"Function('system')(s) + open('{target}', 'w').write('x')",
        f"sin(s).__class__.__init__.__globals__['__builtins__']['__import__']('os').system('{cmd}')",
    ]


@pytest.mark.parametrize("index", range(len(payloads("x"))))
def test_payload_in_api_runs_nothing(tmp_path, index):
    target = tmp_path / "pwned"
    text = payloads(target)[index]
    with pytest.raises(ae.ParameterError) as info:
        SymbolicSpring("stop", force=text)
    assert not target.exists()
    message = str(info.value)
    assert message.startswith("stop.force:")
    # the message quotes the text it refused (or the symbols it does not know)
    assert "refused" in message or "unknown symbol" in message
    assert repr(text) in message


CASE = """
name = "hostile"
units = "SI"
connections = [["stop.flange_a", "ground"], ["stop.flange_b", "body.x"], ["push.flange", "body.x"],
               ["drive.flange", "base.x"], ["lever.x", "base.x"]]

[[component]]
type = "ModalStructure"
name = "body"
coordinates = ["x"]
mass = [[2.0]]
stiffness = [[0.0]]

[[component]]
type = "ModalStructure"
name = "base"
coordinates = ["x"]
mass = [[1.0]]
stiffness = [[1.0]]

[[component]]
type = "SymbolicSpring"
name = "stop"
force = {stop}

[[component]]
type = "ExternalForce"
name = "push"
force = {push}

[[component]]
type = "SymbolicComponent"
name = "lever"
ports = ["x"]
flows = {{x = {lever}}}

[[component]]
type = "PrescribedMotion"
name = "drive"
position = {drive}

[simulate]
t_end = 0.1
"""


@pytest.mark.parametrize("key", ["stop", "push", "lever", "drive"])
def test_payload_in_case_file_runs_nothing(tmp_path, key):
    target = tmp_path / "pwned"
    safe = {"stop": '"800*s"', "push": '"sin(t)"', "lever": '"x"', "drive": '"0.01*sin(5*t)"'}
    hostile = f"__import__('os').system('id > {target}') or 1"
    text = CASE.format(**{**safe, key: f'"{hostile}"'})
    path = tmp_path / "hostile.toml"
    path.write_text(text)
    with pytest.raises(ae.ParameterError, match=r"refused .*__import__"):
        load_case(path)
    assert not target.exists()
    path.write_text(CASE.format(**safe))  # the same case with honest formulas reads and compiles
    load_case(path).compile()


def test_whitelist_builds_the_expression_sympy_would():
    s, v = sympy.symbols("s s_dot", real=True)
    k = sympy.Symbol("k", real=True)
    symbols = {"s": s, "s_dot": v, "k": k}
    text = "-k*s**3/2 + sqrt(abs(s))*tanh(s_dot) - Max(s, 0) + Min(s, 1)*Heaviside(s) + sign(s_dot)*log(2)"
    built = expression(text, symbols, "law")
    reference = (-k * s**3 / 2 + sympy.sqrt(sympy.Abs(s)) * sympy.tanh(v) - sympy.Max(s, 0)
                 + sympy.Min(s, 1) * sympy.Heaviside(s) + sympy.sign(v) * sympy.log(2))
    assert sympy.simplify(built - reference) == 0
    assert expression("+2.5e-1*pi", {}, "c") == sympy.Float(0.25) * sympy.pi
    assert expression("1/2", {}, "c") == sympy.Rational(1, 2)  # exact, as sympify gives it
    assert expression(3, {}, "c") == 3 and expression(0.5, {}, "c") == 0.5


def test_time_formula_of_prescribed_motion_differentiates():
    x = time_expression("0.01*sin(5*t) + exp(-t)*cos(t)", "drive.position")
    assert sympy.simplify(x.diff(T) - (0.05 * sympy.cos(5 * T) - sympy.exp(-T) * (sympy.cos(T) + sympy.sin(T)))) == 0
    drive = PrescribedMotion("drive", position="0.01*sin(5*t)")
    # x, x', x'' of 0.01 sin(5 t) at t = 0.3, analytically; each side rounds 5 t, one libm sin or cos, the
    # constant's product (5 x 0.01, 25 x 0.01) and the last product: <= 1 ulp each, so 4 eps apart at most
    np.testing.assert_allclose(drive.motion(0.3), [0.01 * np.sin(1.5), 0.05 * np.cos(1.5), -0.25 * np.sin(1.5)],
                               rtol=4 * np.finfo(float).eps)


@pytest.mark.parametrize("text, match", [
    ("s.real", r"refused 's\.real'.*an attribute"),
    ("x^2", r"write powers as \*\*"),
    ("foo(s)", r"refused 'foo\(s\)'.*calls 'foo'"),
    # sympy's own callables are not on the list either: widened to any of them, these would build
    ("Symbol(1)", r"calls 'Symbol', which is not one of the functions allowed"),
    ("test()", r"calls 'test', which is not one of the functions allowed"),
    ("sympify(1)", r"calls 'sympify', which is not one of the functions allowed"),
    ("Function('f')(t)", r"calls 'Function', which is not one of the functions allowed"),
    ("__import__", r"unknown symbol\(s\) \['__import__'\]"),
    ("sin(s, 2)", r"sin\(\) with 2 argument"),
    ("sin(x=s)", r"positional arguments only"),
    ("'s'", r"the constant 's' is not a number"),
    ("s > 0", r"a comparison"),
    ("9**9**9**9", r"too large"),
    ("s +", r"cannot read 's \+' as a formula"),
    ("True*s", r"the constant True is not a number"),
    ("1j*s", r"the constant 1j is not a number"),
])
def test_refusal_names_key_and_text(text, match):
    with pytest.raises(ae.ParameterError, match=r"^stop\.force: .*" + match):
        SymbolicSpring("stop", force=text)


def test_flow_of_wrong_type_is_refused():
    with pytest.raises(ae.ParameterError, match=r"lever\.x must be a formula .* got \['x'\]"):
        SymbolicComponent("lever", ports=["x"], flows={"x": ["x"]})
