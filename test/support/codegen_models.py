"""Expression sets written by hand in sympy, independent of the bond-graph engine.

``two_link_inverse`` is the DD2lm rigid-body inverse model (two uniform rods,
a point motor mass at the end of link 1, viscous joint friction); ``oscillator_forward`` is a damped mass-spring in the
constrained-state form E(x)·ẋ = f(x, u) with a scalar energy output.
"""
import sympy as sp

from dd2lm_sim.bondgraph.exprset import ExpressionSet, Function

ARM_PARAMS = sp.symbols("l1 l2 m1 m2 mm b1 b2")


def arm_values(p):
    """The thesis values of ARM_PARAMS from a Params object, by name."""
    a, f = p.arm, p.friction
    return {"l1": a.l1, "l2": a.l2, "m1": a.m1, "m2": a.m2, "mm": a.mm, "b1": f.b1, "b2": f.b2}


def two_link_inverse() -> ExpressionSet:
    """tau = M(q)·a + c(q, v) + b·v, written out by hand (as test/arm_closed_form.py)."""
    l1, l2, m1, m2, mm, b1, b2 = ARM_PARAMS
    q1, q2, v1, v2, a1, a2 = sp.symbols("q1 q2 v1 v2 a1 a2")
    lc2 = l2 / 2
    m22 = m2 * l2 ** 2 / 12 + m2 * lc2 ** 2
    m12 = m22 + m2 * l1 * lc2 * sp.cos(q2)
    m11 = (m1 * l1 ** 2 / 3 + mm * l1 ** 2 + m2 * l2 ** 2 / 12
           + m2 * (l1 ** 2 + lc2 ** 2 + 2 * l1 * lc2 * sp.cos(q2)))
    h = m2 * l1 * lc2 * sp.sin(q2)
    tau = sp.Matrix([m11 * a1 + m12 * a2 - h * (2 * v1 * v2 + v2 ** 2) + b1 * v1,
                     m12 * a1 + m22 * a2 + h * v1 ** 2 + b2 * v2])
    return ExpressionSet(
        name="two-link inverse (hand derivation)",
        vectors={"q": (q1, q2), "v": (v1, v2), "a": (a1, a2)},
        parameters=ARM_PARAMS,
        functions=(Function("tau", ("q", "v", "a"), tau, "joint torques [N*m]"),),
        symbol_docs={"q1": "joint 1 angle [rad]", "q2": "joint 2 angle relative to link 1 [rad]"},
        latex_names={"q1": r"q_1", "q2": r"q_2"},
    )


def oscillator_forward() -> ExpressionSet:
    """Mass m on spring k and damper c, force input F, states (p momentum, s extension)."""
    m, k, c = sp.symbols("m k c", positive=True)
    p, s, force = sp.symbols("p s F")
    return ExpressionSet(
        name="damped oscillator forward",
        vectors={"x": (p, s), "u": (force,)},
        parameters=(m, k, c),
        functions=(
            Function("E", ("x",), sp.Matrix([[1 + s ** 2 / (m * k), 0], [sp.sin(p) / m, 1]]),
                     "an invertible E(x) exercising matrix output"),
            Function("f", ("x", "u"), sp.Matrix([force - k * s - c * p / m, p / m])),
            Function("energy", ("x",), p ** 2 / (2 * m) + k * s ** 2 / 2, "stored energy [J]"),
        ),
    )
