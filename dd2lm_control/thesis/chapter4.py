"""Chapter 4: identification (tables 4.1-4.3), validation (§4.3, table 4.4) and robustness (§4.4).

Our "tests" are the thesis's experiments on the simulated arm under the
thesis preset (100 Hz, the simulated DAQ, stiction of table 4.4): two
identification tests per configuration from different starting positions
(−1.2 and +1.2 rad) and noise seeds, as §4.2.3 ran two per configuration;
the validation tests 7-10 of :mod:`dd2lm_control.validation.scenarios`.
Our arm's friction is table 4.4's, which the thesis adopted from these very
identifications, so the estimates are compared with the range of the
thesis's two tests; inertias as identified/calculated, since our
calculated inertias are the model's.
"""
from __future__ import annotations

import numpy as np

from dd2lm_control.thesis.common import plot_joints, record_of, run_spec, specs
from dd2lm_control.thesis.rows import Tolerance, row
from dd2lm_control.thesis.tasks import nominal_model, task

CH = "ch4"
#: tables 4.1-4.3: method -> quantity -> (test a, test b); "quoted": the calculated I
TABLES = {
    "4.1": {"scenario": "identification-joint1", "joint": 1, "tests": "1-2", "quoted": 0.0153,
            "svf": {"I": (0.0157, 0.0157), "B": (-0.0075, 0.0029), "f1": (0.0613, 0.0493),
                    "f2": (0.0722, 0.0497), "cond": (189, 122)},
            "svd": {"I": (0.0155, 0.0158), "B": (-0.0090, -0.0000), "f1": (0.0632, 0.0554),
                    "f2": (0.0736, 0.0534), "cond": (19.5, 14.9)},
            "linear": {"I": (0.0209, 0.0178), "B": (0.0283, 0.0127), "cond": (20.5, 10.0)}},
    "4.2": {"scenario": "identification-joint1-motor2", "joint": 1, "tests": "3-4", "quoted": 0.0800,
            "svf": {"I": (0.0701, 0.0697), "B": (0.0077, -0.0008), "f1": (0.0310, 0.0496),
                    "f2": (0.0504, 0.0680), "cond": (161, 168)},
            "svd": {"I": (0.0696, 0.0691), "B": (0.0032, -0.0042), "f1": (0.0356, 0.0531),
                    "f2": (0.0553, 0.0726), "cond": (13.5, 12.8)},
            "linear": {"I": (0.0753, 0.0755), "B": (0.0307, 0.0157), "cond": (5.88, 3.82)}},
    "4.3": {"scenario": "identification-joint2", "joint": 2, "tests": "5-6", "quoted": 0.0130,
            "svf": {"I": (0.0132, 0.0116), "B": (0.0000, -0.0026), "f1": (0.0152, 0.0323),
                    "f2": (0.0158, 0.0253), "cond": (3403, 586)},
            "svd": {"I": (0.0098, 0.0098), "B": (-0.0062, -0.0031), "f1": (0.0290, 0.0352),
                    "f2": (0.0317, 0.0275), "cond": (28.8, 22.9)},
            "linear": {"I": (0.0135, 0.0135), "B": (0.0060, 0.0015), "cond": (3.84, 3.11)}},
}
METHODS = ("svf", "svd", "linear")
STARTS = (-1.2, 1.2)   # [rad]: "with different starting positions" (§4.2.3)
SVF_POLES = (2.0, 50.0)  # [rad/s]: the span of C(s) poles the condition numbers are shown over
#: why table 4.4's levels, our arm's, are not those of each table's tests
ADOPTED = {
    "4.1": "table 4.4 took link 1's from test 3 ('the estimates from test 3 seem to provide the "
           "best simulation of the first link', §4.2.4)",
    "4.2": "table 4.4 took link 1's from test 3 ('the estimates from test 3 seem to provide the "
           "best simulation of the first link', §4.2.4)",
    "4.3": "table 4.4 took link 2's from test 5's svf ('remarkable agreement with the friction "
           "parameters quoted', §4.2.4); the svd and test 6 found higher levels",
}
#: validation test -> which joints' set points move
MOVING = {7: (True, True), 8: (True, False), 9: (False, True), 10: (True, True)}


def _identify_table(table: str):
    """Our two tests of ``table``'s configuration: {method: [result of test a, test b]}, the
    calculated inertia [kg·m²] and the runs."""
    from dd2lm_control.identification import identify, make_record, motor_constants
    from dd2lm_control.identification.scenarios import CONFIGURATIONS
    from dd2lm_sim.arm_model import build_arm_model

    cfg = TABLES[table]
    joint = cfg["joint"]
    j = joint - 1
    out, runs = {m: [] for m in METHODS}, []
    for seed, start in enumerate(STARTS):
        spec = specs(cfg["scenario"], seed=seed)[0]
        q0 = list(spec.q0)
        q0[j] = start
        r = run_spec(spec, q0=tuple(q0))
        runs.append(r)
        rec = make_record(joint, r.t, r.q_meas[:, j], r.v_meas[:, j], r.t, r.u_applied[:, j],
                          source=f"{cfg['scenario']} test {seed + 1}")
        motor = motor_constants(nominal_model().params, joint)
        for m in METHODS:
            out[m].append(identify(rec, motor, m))
    overrides = CONFIGURATIONS[cfg["scenario"]][2]
    arm = build_arm_model(nominal_model().params.replace(**overrides))
    calculated = float(np.asarray(arm.rigid.mass_matrix(np.zeros(2)))[j, j])
    return out, calculated, runs


def runs_records(runs, joint: int):
    """One-joint records of our identification runs."""
    from dd2lm_control.identification import make_record

    j = joint - 1
    return [make_record(joint, r.t, r.q_meas[:, j], r.v_meas[:, j], r.t, r.u_applied[:, j]) for r in runs]


def thesis_conditions(record, pole: float = 10.0) -> dict:
    """Condition numbers as §4.2.4 defines them ("the ratio of the highest singular value of
    the data matrix to the lowest"), of the data matrices as §4.2.2 prints them over the whole
    record: svf X = [V/C, sθ/C, sign(ω+|ω|)/C, sign(ω−|ω|)/C] and linear X = [V/C, sθ/C], of
    the normal equations (the routine "squares the data matrix"), C(s) = s + pole ("of the
    same degree as A(s)", first order; the thesis gives no pole); svd
    A = [θ̇, θ, ∫sign(ω+|ω|), ∫sign(ω−|ω|)]. The signals are the 20 Hz pre-filtered ones."""
    from scipy.integrate import cumulative_trapezoid
    from scipy.signal import cont2discrete, lfilter

    from dd2lm_control.identification import prepare_record
    from dd2lm_control.identification.prepare import lowpass

    segments, prepared, threshold = prepare_record(record)
    dt = segments[0].dt
    b, a, _ = cont2discrete(([1.0], [1.0, pole]), dt, method="bilinear")
    b, a = np.ravel(b), np.ravel(a)
    X, A = [], []
    for seg, prep in zip(segments, prepared):
        pos, neg = (prep.v > threshold).astype(float), -(prep.v < -threshold).astype(float)
        X.append(np.column_stack([lfilter(b, a, x) for x in (lowpass(seg.u, dt, 20.0), prep.v, pos, neg)]))
        A.append(np.column_stack([prep.v, prep.q, cumulative_trapezoid(pos, seg.t, initial=0.0),
                                  cumulative_trapezoid(neg, seg.t, initial=0.0)]))
    X, A = np.vstack(X), np.vstack(A)
    return {"svf": np.linalg.cond(X) ** 2, "svd": np.linalg.cond(A), "linear": np.linalg.cond(X[:, :2]) ** 2}


def _table_rows(table: str, ctx):
    """The rows of one table and what the cross-table rows need: (rows, (ours, thesis, mine))."""
    rows = []
    cfg = TABLES[table]
    ours, calculated, runs = _identify_table(table)
    src = f"table {table}"
    tests = cfg["tests"]
    joint = cfg["joint"]
    figure = _plot_identification(ctx, table, runs, ours)

    def thesis(method, key):
        return np.array(cfg[method][key], float)

    def mine(method, key):
        return np.array([getattr(r, key) for r in ours[method]], float)

    ratio_t = [thesis(m, "I") / cfg["quoted"] for m in ("svf", "svd")]
    ratio_o = [mine(m, "I") / calculated for m in ("svf", "svd")]
    a = nominal_model().params.arm
    per_test = "; ".join(f"{m} {', '.join(f'{v:.3f}' for v in x)}" for m, x in zip(("svf", "svd"), ratio_o))
    if table == "4.3":
        why = (f"link 2 is identified through the noisy second tachometer (0.35 rad/s): our tests' "
               f"ratios scatter ({per_test}) as the thesis's do (svf 1.02, 0.89; svd 0.75, 0.75); "
               "the svd under-estimates in both")
    else:
        why = (f"the simulated arm is the model, so svf and svd find its calculated "
               f"{calculated:.4f} kg·m² ({per_test}); the thesis's arm was "
               f"{100 * (1 - np.mean(ratio_t[0])):.0f} % lighter than its calculated {cfg['quoted']:g} kg·m²")
        if table == "4.2":
            implied = (np.mean(thesis("svf", "I")) - a.m1 * a.l1 ** 2 / 3) / a.l1 ** 2
            why += (f", as a second motor of {implied:.2f} kg would be (the model's {a.mm:g} kg is "
                    "otwolm_mpa.m's; appendix A weighs the motor at 0.44 kg)")
    rows.append(row(f"table{table}-inertia", CH, src, f"identified/calculated inertia, svf and svd (tests {tests})",
              [x.mean() for x in ratio_t], [x.mean() for x in ratio_o],
              Tolerance("range", 0.05, why="the thesis's two tests ±0.05"), tests=ratio_t, reason=why,
              figure=figure, thesis_figure=f"figs 4.6-4.11 (table {table})"))
    f_t = [thesis(m, k) for m in ("svf", "svd") for k in ("f1", "f2")]
    f_o = [mine(m, k) for m in ("svf", "svd") for k in ("f1", "f2")]
    rows.append(row(f"table{table}-stiction", CH, src, f"Coulomb levels f1, f2 by svf, then svd (tests {tests})",
              [x.mean() for x in f_t], [x.mean() for x in f_o],
              Tolerance("range", 0.005, why="friction belongs to the joint: the range of the "
                        f"thesis's tests of joint {joint} ({_joint_test_names(joint)}) ±0.005 N·m"),
              tests=[_joint_tests(table, m, k) for m in ("svf", "svd") for k in ("f1", "f2")],
              reason=f"our arm has table 4.4's levels ({_levels(joint)}), which svf and svd recover "
                     f"({', '.join(f'{x.mean():.4f}' for x in f_o)} N·m); {ADOPTED[table]}",
              unit="N·m"))
    b_t = [thesis(m, "B") for m in ("svf", "svd")]
    b_o = [mine(m, "B") for m in ("svf", "svd")]
    rows.append(row(f"table{table}-viscous", CH, src, f"viscous slope B with stiction, svf and svd (tests {tests})",
              [x.mean() for x in b_t], [x.mean() for x in b_o],
              Tolerance("range", 0.002, why=f"the range of the thesis's tests of joint {joint} "
                        f"({_joint_test_names(joint)}) ±0.002 N·m·s/rad"),
              tests=[_joint_tests(table, m, "B") for m in ("svf", "svd")],
              reason=f"our arm has table 4.4's stiction-model B ({_slope(joint)}), which svf and svd "
                     f"recover ({', '.join(f'{x.mean():.4f}' for x in b_o)}); table 4.4 took it from "
                     f"test {3 if joint == 1 else 5}'s svf; the thesis's svd put "
                     f"{', '.join(f'{v:.4f}' for v in b_t[1])} N·m·s/rad into B on its arm",
              unit="N·m·s/rad"))
    records = runs_records(runs, joint)
    sweep = {pole: thesis_conditions(records[0], pole) for pole in SVF_POLES}
    return rows, (ours, thesis, mine, [thesis_conditions(r) for r in records], sweep)


def _joint_test_names(joint: int) -> str:
    return "tests 1-4" if joint == 1 else "tests 5-6"


def _joint_tests(table: str, method: str, key: str) -> list[float]:
    """The thesis's values of ``key`` by ``method`` over every test of ``table``'s joint."""
    joint = TABLES[table]["joint"]
    return [v for t in TABLES.values() if t["joint"] == joint for v in t[method][key]]


def _span(sweep: dict, method: str) -> str:
    values = [sweep[p][method] for p in SVF_POLES]
    return f"{min(values):.3g}-{max(values):.3g}"


def _slope(joint: int) -> str:
    f = nominal_model().params.friction
    return f"{f.B_1 if joint == 1 else f.B_2:g} N·m·s/rad"


def _levels(joint: int) -> str:
    f = nominal_model().params.friction
    return (f"{f.f1_1:g}/{f.f2_1:g} N·m" if joint == 1 else f"{f.f1_2:g}/{f.f2_2:g} N·m")


def _plot_identification(ctx, table, runs, ours):
    """Measured velocity and the svf model's open-loop simulation of our first test (figs 4.6-4.11)."""
    path = ctx.figure(f"table-{table}-identification.png")
    if path is None:
        return None
    from dd2lm_control.identification import make_record, motor_constants, prepare_record
    from dd2lm_control.identification.simulate import simulate_joint
    from dd2lm_control.plotting import joint_figure, save_joint_figure

    cfg = TABLES[table]
    j = cfg["joint"] - 1
    r = runs[0]
    rec = make_record(j + 1, r.t, r.q_meas[:, j], r.v_meas[:, j], r.t, r.u_applied[:, j])
    motor = motor_constants(nominal_model().params, j + 1)
    segments, prepared, _ = prepare_record(rec)
    fig, (ax_q, ax_v) = joint_figure()
    for k, (seg, prep) in enumerate(zip(segments, prepared)):
        for m, style in (("svf", "C3-"), ("svd", "C2--")):
            q, v = simulate_joint(ours[m][0], motor, seg.t, seg.u, prep.q[0], prep.v[0])
            ax_q.plot(seg.t, q, style, lw=1, label=f"{m} model, open loop" if k == 0 else None)
            ax_v.plot(seg.t, v, style, lw=1)
        ax_q.plot(seg.t, seg.q, "k-", lw=0.8, label="measured" if k == 0 else None)
        ax_v.plot(seg.t, seg.v, color="0.6", lw=0.6)
    ax_q.set_ylabel(f"link {j + 1} angle [rad]")
    ax_v.set_ylabel(f"link {j + 1} velocity [rad/s]")
    save_joint_figure(fig, (ax_q, ax_v), f"table {table} configuration, test {cfg['tests'][0]}: "
                      "measured and identified models (100 Hz, simulated DAQ)", path)
    return path.name


@task(CH, [f"table{t}-{k}" for t in TABLES for k in ("inertia", "stiction", "viscous")]
      + ["tables4.1-4.3-cond-svd", "tables4.1-4.3-cond-svf", "s4.2.4-linear-viscous"], cost=9.0)
def identification(ctx):
    """Tables 4.1-4.3 and the findings of §4.2.4's discussion."""
    found = {}
    for table in TABLES:
        rows, found[table] = _table_rows(table, ctx)
        yield from rows
    yield from _cross_table_rows(found)


def _cross_table_rows(found):
    """The rows over all three tables: condition numbers and §4.2.4's findings."""
    excess_t, excess_o = [], []
    cond = {m: ([], [], []) for m in METHODS}          # thesis means, thesis tests, ours
    for ours, thesis, mine, conds, _ in found.values():
        excess_t.append(np.mean(thesis("linear", "B")) - np.mean(thesis("svf", "B")))
        excess_o.append(np.mean(mine("linear", "B")) - np.mean(mine("svf", "B")))
        for m in METHODS:
            cond[m][0].append(np.mean(thesis(m, "cond")))
            cond[m][1].append(list(thesis(m, "cond")))
            cond[m][2].append(np.mean([c[m] for c in conds]))
    how = Tolerance("factor_range", 2.0, why="a condition number depends on the signals' scale ('not "
                    "a reliable indication', §4.2.4): within a factor 2 of the thesis's tests")
    yield row("tables4.1-4.3-cond-svd", CH, "tables 4.1-4.3", "svd condition numbers (of the data "
              "matrix A, §4.2.4's definition), tables 4.1, 4.2, 4.3", cond["svd"][0], cond["svd"][2], how,
              tests=cond["svd"][1], reason="the data matrices' scales differ",
              note="computed as the thesis defines them, over the whole record; the project's "
                   "identification itself restarts its integrals after every stretch held by stiction")
    yield row("tables4.1-4.3-cond-svf", CH, "tables 4.1-4.3", "svf, then linear-method condition numbers "
              "(of the normal equations), tables 4.1, 4.2, 4.3", cond["svf"][0] + cond["linear"][0],
              cond["svf"][2] + cond["linear"][2], how, tests=cond["svf"][1] + cond["linear"][1],
              reason="both filter the data with the state-variable filter C(s) = s + λ, whose pole "
                     "the thesis does not give (ours λ = 10 rad/s): λ weights the voltage against the "
                     "velocity and the stiction columns, and no λ gives all six: over λ = "
                     f"{SVF_POLES[0]:g}-{SVF_POLES[1]:g} rad/s our first tests give svf "
                     + ", ".join(f"{_span(t[4], 'svf')}" for t in found.values()) + " and linear "
                     + ", ".join(f"{_span(t[4], 'linear')}" for t in found.values())
                     + " against the thesis's 122-189, 161-168, 586-3403 and 10-20, 3.8-5.9, 3.1-3.8")
    yield row("s4.2.4-linear-viscous", CH, "§4.2.4", "linear method's B minus the svf B with stiction, "
              "tables 4.1, 4.2, 4.3 ('confuse non-linear stiction for viscous friction')",
              excess_t, excess_o, Tolerance("factor", 3.0, why="the excess is about f/|ω| of the "
                                            "trajectory's slow parts, whose speeds we reconstructed"),
              reason="the excess B is the Coulomb level over the typical speed of the slow parts; "
                     "our reconstructed set point moves at other speeds than figure 4.3's",
              unit="N·m·s/rad")


@task(CH, ["table4.4-friction", "s4.3.2-closed-loop-vaf", "s4.3.2-friction-not-critical",
           "s4.3.2-stiction-stationary", "fig4.24-open-loop-viscous", "fig4.24-open-loop-worse"],
      cost=14.0)
def validation(ctx):
    """§4.3: closed- and open-loop simulations of tests 7-10 with no, viscous and stiction friction."""
    from dd2lm_control import gains as G
    from dd2lm_control.controllers import make_controller
    from dd2lm_control.validation import validate, validation_plant
    from dd2lm_sim.arm_model import build_arm_model

    p = nominal_model().params.replace(b2=0.003)      # table 4.4's linear friction for link 2
    model = build_arm_model(p)
    f = p.friction
    used = [f.b1, f.B_1, f.f1_1, f.f2_1, f.b2, f.B_2, f.f1_2, f.f2_2]
    yield row("table4.4-friction", CH, "table 4.4", "friction of the chapter-4 simulations: link 1 "
              "linear B; stiction B, f1, f2; link 2 the same", [0.03, 0.005, 0.04, 0.055, 0.003, 0.0,
                                                               0.015, 0.015], used,
              Tolerance("rel", 1e-9, 1e-12), unit="N·m·s/rad, N·m",
              note="the default config has b2 = 0.01 (otwolm_mpa.m's, the observer's); the thesis "
                   "preset's chapter-4 simulations use table 4.4's 0.003")
    frictions = ("none", "viscous", "stiction")
    closed, stationary, rest = {}, {}, {}
    for test in (7, 8, 9, 10):
        result = run_spec(specs(f"validation-test{test}")[0])
        rec = record_of(result, f"test {test}")
        closed[test], sims = {}, {}
        for fr in frictions:
            controller = make_controller("independent_joint", model, **G.TABLE_5_1)
            sims[fr], closed[test][fr] = validate(rec, validation_plant(model, fr, 1e-3),
                                                  "closed-loop", controller)
        still = np.abs(result.v) < 1e-3                   # the arm at rest (true state)
        stationary[test] = {fr: float(np.mean((np.abs(sims[fr].v) < 1e-3) == still)) for fr in frictions}
        rest[test] = (float(np.mean(still)), float(np.mean(np.abs(sims["stiction"].v) < 1e-3)))
        if test == 7:
            rec7, closed_sims = rec, sims
    opened, open_sims = {}, {}
    for fr in frictions:
        open_sims[fr], opened[fr] = validate(rec7, validation_plant(model, fr, 1e-3), "open-loop")
    fig_closed = _plot_validation(ctx, "fig-4.16-test7-closed-loop.png", rec7, closed_sims,
                                  "test 7: actual and closed-loop simulated link positions")
    fig_open = _plot_validation(ctx, "fig-4.24-test7-open-loop.png", rec7, open_sims,
                                "test 7: actual and open-loop simulated link positions")
    vaf = [min(v for v, j in zip(closed[t]["stiction"]["position"]["vaf"], MOVING[t]) if j)
           for t in (7, 8, 9, 10)]
    yield row("s4.3.2-closed-loop-vaf", CH, "§4.3.2", "closed-loop simulation, stiction model: "
              "position VAF (worse moving joint), tests 7-10 ('capable of simulating the dynamics "
              "accurately')", [95.0] * 4, vaf, Tolerance("at_least", why="95 % variance accounted for"),
              reason="the recorded positions carry the simulated DAQ's noise and quantisation, the "
                     "simulation none", unit="%", figure=fig_closed, thesis_figure="figs 4.16-4.23")
    ratio = [max(np.array(closed[t]["none"]["position"]["rms"]) /
                 np.array(closed[t]["stiction"]["position"]["rms"])) for t in (7, 8, 9, 10)]
    yield row("s4.3.2-friction-not-critical", CH, "§4.3.2", "closed loop: RMS position error of the "
              "frictionless model / the stiction model (worse joint), tests 7-10 ('no great "
              "improvement')", [2.0] * 4, ratio, Tolerance("at_most", why="'no great improvement': "
                                                           "at most twice"),
              reason="with the PD loop closed the friction model matters more here than on the "
                     "thesis's arm", thesis_figure="figs 4.16-4.23")
    gain = [stationary[t]["stiction"] - stationary[t]["none"] for t in (7, 8, 9, 10)]
    yield row("s4.3.2-stiction-stationary", CH, "§4.3.2", "share of samples whose rest/motion the "
              "stiction model predicts right, minus the frictionless model's, tests 7-10 ('more "
              "capable of predicting the stationary periods')", [0.0] * 4, gain,
              Tolerance("at_least", why="stiction no worse than no friction"),
              reason="our arm rests less than the noise-free simulation: its PD is driven by the "
                     "measured velocities, whose noise (second tachometer 0.35 rad/s, ×28 V·s/rad) "
                     "breaks stiction; share of samples at rest, arm / stiction simulation: "
                     + ", ".join(f"test {t} {a:.2f}/{b:.2f}" for t, (a, b) in rest.items()))
    o = opened
    err = {fr: max(o[fr]["position"]["rms"]) for fr in frictions}
    yield row("fig4.24-open-loop-viscous", CH, "fig 4.24", "test 7 open loop: RMS position error of "
              "the linear-friction model / the stiction model (worse joint; 'particularly poor')",
              1.0, err["viscous"] / err["stiction"], Tolerance("at_least", why="viscous the worse"),
              reason=f"open-loop RMS errors none {err['none']:.3g}, viscous {err['viscous']:.3g}, "
                     f"stiction {err['stiction']:.3g} rad", figure=fig_open, thesis_figure="fig 4.24")
    c = closed[7]
    yield row("fig4.24-open-loop-worse", CH, "fig 4.24", "test 7, stiction model: open-loop / "
              "closed-loop RMS position error ('none of the models provides an accurate "
              "simulation' open loop)", 2.0,
              max(o["stiction"]["position"]["rms"]) / max(c["stiction"]["position"]["rms"]),
              Tolerance("at_least", why="open loop at least twice the closed loop's error"),
              reason=f"our arm's friction is the stiction model's own, so its open-loop simulation "
                     f"drifts only with the noise (RMS {max(o['stiction']['position']['rms']):.3g} rad "
                     f"open loop, {max(c['stiction']['position']['rms']):.3g} rad closed loop)",
              thesis_figure="fig 4.24")


def _plot_validation(ctx, name, rec, sims, title):
    path = ctx.figure(name)
    series = [("actual (measured)", rec.q, "k-"), ("set point", rec.q_ref, "C7--")]
    series += [(f"{fr} friction", s.q, f"C{k}-") for k, (fr, s) in enumerate(sims.items())]
    return plot_joints(path, title + " (100 Hz, simulated DAQ)", rec.t, series, "angle [rad]")


@task(CH, ["s4.4-most-sensitive", "s4.4-stiction-robust"], cost=10.0)
def sensitivity(ctx):
    """§4.4: halve and double six parameters on test 7's trajectory; rank their effect."""
    from dd2lm_control import robustness
    from dd2lm_control.experiments import ScenarioOptions

    nominal, variants = robustness.sweep("validation-test7", nominal_model(),
                                         ScenarioOptions(preset="thesis"), jobs=1)
    table = robustness.table(nominal, variants)
    effect = {}
    for r in table[1:]:
        effect[r["parameter"]] = max(effect.get(r["parameter"], 0.0), float(np.max(r["rms_from_nominal"])))
    ranked = sorted(effect, key=effect.get, reverse=True)
    rank = {name: ranked.index(name) + 1 for name in ranked}
    text = ", ".join(f"{n} {effect[n]:.3g} rad" for n in ranked)
    figure = None
    if ctx.figures is not None:
        paths = robustness.plot(ctx.figures / "robustness", nominal, variants)
        names = []
        for k, path in enumerate(paths):
            target = ctx.figure(f"fig-4.{25 + k}-robustness.png")
            path.replace(target)
            names.append(target.name)
        (ctx.figures / "robustness").rmdir()
        figure = ", ".join(names)
    yield row("s4.4-most-sensitive", CH, "§4.4", "ranks of k2_2 and m2 among the six parameters by "
              "their effect on test 7 ('most sensitive to ... the second motor torque constant and "
              "the inertia of the second link')", [1.0, 2.0], sorted([rank["k2_2"], rank["m2"]]),
              Tolerance("equal"), reason=f"largest RMS departure from nominal per parameter: {text}",
              note=f"effects: {text}", figure=figure, thesis_figure="figs 4.25-4.26")
    yield row("s4.4-stiction-robust", CH, "§4.4", "ranks of the two joints' stiction levels ('robust "
              "to changes in the stiction parameters')", [5.0, 6.0],
              sorted([rank["stiction 1"], rank["stiction 2"]]), Tolerance("at_least"),
              reason=f"largest RMS departure from nominal per parameter: {text}",
              thesis_figure="figs 4.25-4.26")
