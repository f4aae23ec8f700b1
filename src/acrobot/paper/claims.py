"""Section "Claims of the paper, tested": every claim of sec. II-IV in one table.

Built *from* the other sections' results (``Section.data``), never recomputed: each group of
claims below reads the sections it names. Verdicts by stated rules: a convergence claim
"holds" if the printed gains meet it (the global claim: joint 2° on at least 99 % of the
grid), "holds with another gain sign" if some other sign pattern of the printed magnitudes
does (section "Other gain signs"), "partly" states what is true, else "does not hold".
A row is ``[claim, how tested, measured (literal), measured (consistent), verdict (literal),
verdict (consistent)]``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..controllers.com_sip import PAPER_GAINS
from ..params import AcrobotParams
from . import markdown as md
from .config import VARIANT_NAMES, ReproConfig
from .section import Section, SectionSpec
from .structure import eig_text

__all__ = ["section_claims", "CLAIM_GROUPS", "NEEDS", "SPEC"]

Row = list[str]
Data = dict[str, dict[Any, Any]]  # section key -> its data


def _both(claim: str, test: str, measured: str, verdict: str) -> Row:
    return [claim, test, measured, measured, verdict, verdict]


def _per(claim: str, test: str, meas: dict[str, str], verd: dict[str, str]) -> Row:
    return [claim, test, meas["literal"], meas["consistent"], verd["literal"], verd["consistent"]]


def _sign_alternatives(signs: dict, variant: str, key: str) -> list[str]:
    """The other sign patterns of the printed magnitudes for which ``key`` holds."""
    return [
        md.gains(g)
        for (v, g), info in signs.items()
        if v == variant and info[key] and tuple(g) != tuple(PAPER_GAINS)
    ]


def _structure(cfg: ReproConfig, params: AcrobotParams, s: Data) -> list[Row]:
    """Sec. II, structure: sections "Structural claims" and "The denominator"."""
    m, den = s["model"], s["denominator"]
    ok17 = m["eq17_err"] < 1e-6 * max(1.0, m["eq17_scale"])  # FD error bound: h² ~ 1e-10
    rows = [
        _both(
            "τa = 0 at the inverted equilibrium (controller (25)-(26) at x = 0)",
            f"τa(0) for {m['n_gain_sets']} gain sets; plant q̈ at x = 0, τ = 0",
            f"max abs(τa) = {md.g(m['tau0'])} N m, max abs(q̈) = {md.g(m['acc0'])}",
            md.verdict(m["tau0"] < 1e-9 and m["acc0"] < 1e-9),
        ),
        _both(
            "Joints coupled: Mpa ≠ 0 (sec. II assumption)",
            "Mpa over θa (3601 points, root search)",
            f"Mpa = 0 at θa = {', '.join(f'{z:.2f}°' for z in m['mpa_zeros_deg'])}",
            md.verdict(not m["mpa_zeros_deg"], partly="Mpa vanishes there (Mp = 0)"),
        ),
        _both(
            "(17): θ̈s = A θ̈a + P θ̈p + O",
            f"{cfg.check_samples} random states vs central difference of θ̇s along the flow",
            f"max error {md.g(m['eq17_err'])} rad/s²",
            md.verdict(ok17),
        ),
        _both(
            "No singularity in (16) for nonzero lengths and masses",
            "min rs (denominator rs⁴) and min hypot(A, P) over the angle grid",
            f"min rs = {md.g(m['rs_min'], 4)} m (= abs(k1 − k2)), min hypot(A, P) = "
            f"{md.g(m['ap_min'])}",
            md.verdict(m["rs_min"] > 0 and m["ap_min"] > 0) + " (for these values; rs = 0 is "
            "possible when (mp lcp + ma lp) = ma lca)",
        ),
        _both(
            "Radial acceleration cannot be commanded with the links aligned (why virtual "
            "forces (19)-(24))",
            "∂rs/∂(θp, θa) at θa = 0 over θp",
            f"max abs(∂rs/∂q) = {md.g(m['radial_aligned'])} m/rad",
            md.verdict(m["radial_aligned"] < 1e-9),
        ),
        _both(
            "Printed C coefficients and D (under (20)) (defect 3)",
            "printed expressions vs Jᵀ/diag(M) at random states",
            f"Ca: {md.g(m['Ca_err'])}; Cp with printed D: {md.g(m['C_printed_err'])}; with "
            f"D = ms Mpp: {md.g(m['C_fixed_err'])} (max rel. errors)",
            md.verdict(
                m["C_printed_err"] < 1e-9,
                partly=f"only with D's term × la (then {md.g(m['C_fixed_err'])})",
            ),
        ),
        _both(
            "The denominator of (25) is always nonzero",
            "A + Mp P on the dense angle grid, rates and gains varied, minimum refined",
            f"min abs = {md.g(den['min_refined'], 4)} at θa = "
            f"{round(den['min_refined_tha_deg'], 4) + 0.0:.4f}° "
            f"(links aligned), {den['sign']} everywhere; independent of θp, rates, variant, gains",
            md.verdict(den["min_refined"] > 1e-6) + ": nearest to zero with the links aligned",
        ),
    ]
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        ev, zero = m["eig"][("printed", v)]
        meas[v] = eig_text(ev)
        nz = int(zero.sum())
        verd[v] = (
            "does not hold: an unstable eigenvalue"
            if np.max(ev.real) > 0
            else f"not shown at linear order: {nz} zero eigenvalues"
            if nz
            else "holds"
        )
    rows.append(
        _per(
            "The printed gains stabilise the inverted equilibrium (linearisation)",
            "eigenvalues of the closed-loop Jacobian at x = 0",
            meas,
            verd,
        )
    )
    return rows


def _fig2(cfg: ReproConfig, params: AcrobotParams, s: Data) -> list[Row]:
    """Sec. II, Fig. 2: section "Fig. 2"."""
    f2 = s["fig2"]
    return [
        _per(
            "Fig. 2: θs = two superposed sinusoids (fast: spinning elbow; slow: whole body)",
            "θs spectrum: two peaks ≥ 3× apart; θa rotation rate",
            {
                v: f"{md.g(f2[v]['fast_hz'], 3)} Hz / {md.deg(f2[v]['fast_amp'])} and "
                f"{md.g(f2[v]['slow_hz'], 3)} Hz / {md.deg(f2[v]['slow_amp'])}; θa at "
                f"{md.g(f2[v]['theta_a_rate'], 3)} Hz"
                for v in VARIANT_NAMES
            },
            {v: md.verdict(f2[v]["two_peaks"] and f2[v]["ratio"] >= 3.0) for v in VARIANT_NAMES},
        ),
        _per(
            "Fig. 2: the slow amplitude diminishes",
            "exponential fit to the slow envelope peaks",
            {v: f"decay rate {md.g(f2[v]['decay_rate'])} 1/s" for v in VARIANT_NAMES},
            {
                v: md.verdict(f2[v]["decays"])
                if math.isfinite(f2[v]["decay_rate"])
                else f"not measured: {f2[v]['n_lobes']} slow lobe(s) in {cfg.fig2_t:g} s, a "
                "fit needs 2"
                for v in VARIANT_NAMES
            },
        ),
    ]


def _kapitza(cfg: ReproConfig, params: AcrobotParams, s: Data) -> list[Row]:
    """Sec. III: sections "Kapitza analysis of the Acrobot" and "The classic Kapitza pendulum"."""
    kp, pend = s["kapitza"], s["pendulum"]
    rows = [
        _per(
            "Fig. 2 case: the slow motion sits at the minimum of U_eff (47)",
            "tangential and radial U_eff minima vs simulated slow equilibrium",
            {
                v: f"θs: min {md.deg(kp['fig2'][v]['t_min'])}"
                f"{'' if kp['fig2'][v]['t_interior'] else ' (edge)'} vs sim "
                f"{md.deg(kp['fig2'][v]['t_sim'])}; rs: min {md.g(kp['fig2'][v]['r_min'], 3)} m "
                f"vs {md.g(kp['fig2'][v]['r_sim'], 3)} m"
                for v in VARIANT_NAMES
            },
            {
                v: md.verdict(
                    kp["fig2"][v]["t_interior"]
                    and abs(kp["fig2"][v]["t_min"] - kp["fig2"][v]["t_sim"]) < math.radians(2),
                    partly="radial only" if kp["fig2"][v]["r_interior"] else None,
                )
                for v in VARIANT_NAMES
            },
        )
    ]
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        c = kp["confusion"][v]
        j, sl = c["joint"], c["slow"]
        meas[v] = (
            f"vs joint: TP {j['TP']} FP {j['FP']} FN {j['FN']} TN {j['TN']}; vs CoM "
            f"balance: TP {sl['TP']} FP {sl['FP']} FN {sl['FN']} TN {sl['TN']}"
        )
        useful = sl["TP"] > 0 and (sl["TP"] + sl["TN"]) >= 0.9 * c["n"]
        positives = sl["TP"] + sl["FP"]
        balanced = sl["TP"] + sl["FN"]
        verd[v] = (
            md.verdict(useful)
            if positives
            else (
                f"does not hold: no state is predicted stable, yet the CoM balances from "
                f"{balanced} of {c['n']}"
                if balanced
                else "not testable: nothing predicted stable, nothing balances"
            )
        )
    rows.append(
        _per(
            "Kapitza argument: U_eff minimum at upright ⇒ the system converges (global stability)",
            f"kapitza_prediction_vs_convergence, {cfg.kapitza_n}² grid at rest, printed gains",
            meas,
            verd,
        )
    )
    rows.append(
        _both(
            "Kapitza pendulum: upright stable for a²ω² > 2gl (effective potential); Floquet "
            "gives the stability chart",
            "thresholds by Floquet, effective (47), simulation",
            f"textbook vs Floquet ≤ {md.pct3(pend['text_err_small'])} and effective vs Floquet "
            f"≤ {md.pct3(pend['eff_err_small'])} for a/l ≤ 0.05 (at most "
            f"{md.pct3(pend['eff_err_max'])} up to a/l = {max(cfg.pendulum_ratios):g}); "
            f"simulation vs Floquet ≤ {md.pct3(pend['sim_err'])}",
            md.verdict(pend["eff_err_small"] < 0.05) + " (to first order in a/l)",
        )
    )
    return rows


def _posture(cfg: ReproConfig, params: AcrobotParams, s: Data) -> list[Row]:
    """Sec. III, Kpr = 0 'hunched': sections "Kpr and the posture" and "Kapitza"."""
    kpr, kp = s["claims_runs"], s["kapitza"]
    kpr0_gains = (PAPER_GAINS[0], PAPER_GAINS[1], 0.0, PAPER_GAINS[3])
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        k0, k1 = kpr[v]["kpr0"], kpr[v]["kpr"]
        hunched = k0["rs_mean"] < params.r_upright - 0.05  # 5 cm: well outside the ripple
        at_rest = k0["rate_max"] < 0.05  # the joint-rate bound of the project's criterion
        meas[v] = (
            f"Kpr = 0: mean rs {md.g(k0['rs_mean'], 3)} m, max rate {md.g(k0['rate_max'], 2)} "
            f"rad/s; Kpr = {PAPER_GAINS[2]:g}: {md.g(k1['rs_mean'], 3)} m, "
            f"{md.g(k1['rate_max'], 2)} rad/s (r_des {md.g(params.r_upright, 4)} m); Fig. 2 "
            f"gains (Kpr = 0): slow rs {md.g(kp['fig2'][v]['r_sim'], 3)} m"
        )
        extends = k1["rs_mean"] > k0["rs_mean"] + 0.05
        note = "" if extends else f"; Kpr = {PAPER_GAINS[2]:g} does not extend it (not at rest)"
        verd[v] = (
            md.verdict(hunched and at_rest) + note
            if hunched and at_rest
            else md.verdict(False, partly="hunched but not at rest" if hunched else None)
        )
    return [
        _per(
            "Kpr = 0 ⇒ 'hunched' final posture (Kpr extends the Acrobot)",
            f"Fig. 3 state with {md.gains(kpr0_gains, minus='−')} vs "
            f"{md.gains(PAPER_GAINS, minus='−')}, and the Fig. 2 run",
            meas,
            verd,
        )
    ]


def _convergence(cfg: ReproConfig, params: AcrobotParams, s: Data) -> list[Row]:
    """Sec. IV, "from any initial position or velocity": the basin and sign sections."""
    rest, vel, signs, hor = s["rest"]["runs"], s["velocity"]["runs"], s["signs"], s["horizon"]
    rows = []
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        run = rest[(v, "printed")]
        tuned = rest.get((v, "tuned"))
        meas[v] = (
            f"at rest, printed: joint 2° {md.pct(run.fraction('joint_2'))}, CoM 2°/2 cm "
            f"{md.pct(run.fraction('com_2'))}, θs 2° {md.pct(run.fraction('ths_2'))}"
            + (
                f"; tuned: joint 2° {md.pct(tuned.fraction('joint_2'))}, θs 2° "
                f"{md.pct(tuned.fraction('ths_2'))}"
                if tuned is not None
                else ""
            )
        )
        alt = [
            md.gains(g)
            for (vv, g), info in signs.items()
            if vv == v and info["grid_j2"] >= 0.99 and tuple(g) != tuple(PAPER_GAINS)
        ]
        verd[v] = md.verdict(
            run.fraction("joint_2") >= 0.99,
            alt,
            partly=(
                f"the CoM angle is held from {md.pct(run.fraction('ths_2'))}"
                " of the states, the joints never settle"
            )
            if run.fraction("ths_2") >= 0.5
            else None,
        )
    rows.append(
        _per(
            "Printed gains bring the system to upright from any initial angular position",
            f"basin map {cfg.rest_n}² at rest, {cfg.rest_t:g} s (+ window); sign study",
            meas,
            verd,
        )
    )
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        run = vel[(v, "printed")]
        fr = [run.fraction("joint_2", k) for k in range(len(cfg.velocities))]
        th = [run.fraction("ths_2", k) for k in range(len(cfg.velocities))]
        meas[v] = "; ".join(
            f"({a:g}, {b:g}): joint 2° {md.pct(f)}, θs 2° {md.pct(t)}"
            for (a, b), f, t in zip(cfg.velocities, fr, th, strict=True)
        )
        verd[v] = md.verdict(min(fr) >= 0.99)
    rows.append(
        _per("… or initial velocity", f"velocity slices {cfg.vel_n}², {cfg.vel_t:g} s", meas, verd)
    )
    meas, verd = {}, {}
    h0, h1 = cfg.horizons[0], cfg.horizons[-1]
    for v in VARIANT_NAMES:
        p = hor["persist"][(v, "printed")]
        runs_h = hor["runs"][(v, "printed")]
        n_grid = runs_h[h0].tail["ths_2"].size
        meas[v] = (
            "joint 2° at "
            + ", ".join(f"{h:g} s: {md.pct(runs_h[h].fraction('joint_2'))}" for h in cfg.horizons)
            + f"; θs 2° at {h0:g} s → still at {h1:g} s: {p['ths_2'][0]} → {p['ths_2'][1]} "
            f"of {n_grid}"
        )
        frac = runs_h[h1].fraction("joint_2")
        verd[v] = md.verdict(
            frac >= 0.99, partly=(f"{md.pct(frac)} by {h1:g} s" if frac > 0 else None)
        )
    rows.append(
        _per(
            "… eventually settling stably (given time: longer horizons)",
            f"{hor['runs'][('literal', 'printed')][h0].tail['ths_2'].shape[-1]}² grid at "
            "horizons " + ", ".join(f"{h:g}" for h in cfg.horizons) + " s",
            meas,
            verd,
        )
    )
    return rows


def _helicopter(cfg: ReproConfig, params: AcrobotParams, s: Data) -> list[Row]:
    """Sec. IV, the helicopter remark: sections "The helicopter remark" and "at rest"."""
    line, rest = s["line"]["info"], s["rest"]["runs"]
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        li = line[(v, "printed")]
        meas[v] = (
            f"helicopter for abs(θp) > 60°: {md.pct(li['heli_far'])}, ≤ 60°: "
            f"{md.pct(li['heli_near'])}; from as little as "
            f"{md.g(li['first_heli_deg'], 3)}°; parallel to ground: "
            f"{li['parallel_heli']}/4"
        )
        holds = li["heli_far"] >= 0.9 and li["heli_near"] <= 0.1
        verd[v] = md.verdict(
            holds, partly="helicopter also below 60°" if li["heli_far"] >= 0.9 else None
        )
    rows = [
        _per(
            "Helicopter motion for θp > 60° (θa = 0) or links parallel to the ground",
            f"line of {cfg.line_n} θp at θa = 0, and (±90°, 0/180°)",
            meas,
            verd,
        )
    ]
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        run = rest[(v, "printed")]
        heli = np.asarray(run.ds["helicopter"].values)
        n_h = int(heli.sum())
        j2 = int((heli & run.tail["joint_2"]).sum())
        t2 = int((heli & run.tail["ths_2"]).sum())
        meas[v] = f"of {n_h} helicopter runs: {j2} joint 2°, {t2} θs 2°"
        verd[v] = md.verdict(
            n_h > 0 and j2 >= 0.9 * n_h,
            partly="the CoM angle is held, the elbow keeps spinning"
            if n_h and t2 >= 0.5 * n_h
            else None,
        )
    rows.append(
        _per(
            "… then transitions to oscillations and settles stably at upright",
            f"helicopter runs of the at-rest map, judged after {cfg.rest_t:g} s",
            meas,
            verd,
        )
    )
    return rows


def _settles(f: dict[str, Any]) -> str:
    return "settles at " + md.g(f["settle"], 3) + " s" if f["converged"] else "no"


def _fig3(cfg: ReproConfig, params: AcrobotParams, s: Data) -> list[Row]:
    """Sec. IV, Fig. 3: sections "Fig. 3" and "Other gain signs"."""
    f3, signs = s["fig3"], s["signs"]
    meas, verd, m2, v2, m3, v3 = {}, {}, {}, {}, {}, {}
    for v in VARIANT_NAMES:
        f = f3[v]
        meas[v] = (
            f"joint 2°: {_settles(f)}; "
            f"last 5 s: θs [{md.deg(f['ths_min'])}, {md.deg(f['ths_max'])}], rs "
            f"[{md.g(f['rs_min'], 3)}, {md.g(f['rs_max'], 3)}] m, θa "
            f"[{md.deg(f['tha_min'])}, {md.deg(f['tha_max'])}]"
        )
        verd[v] = md.verdict(f["converged"], _sign_alternatives(signs, v, "fig3"))
        m2[v] = (
            f"θa > 0 from t = {md.g(f['t_tha_pos'], 3)} s, θp < 0 from t = "
            f"{md.g(f['t_thp_neg'], 3)} s"
        )
        v2[v] = md.verdict(f["t_tha_pos"] < 2.0 and f["t_thp_neg"] < 2.0)
        m3[v] = (
            f"peak abs(τa): first 2 s {md.g(f['tau_first'], 3)} N m, last 2 s "
            f"{md.g(f['tau_last'], 3)} N m"
        )
        v3[v] = md.verdict(f["tau_last"] < 0.1 * f["tau_first"])
    return [
        _per(
            "Fig. 3: from θp = 10°, θa = −35° the system settles at upright",
            "simulation, project criterion; sign study",
            meas,
            verd,
        ),
        _per(
            "Fig. 3: initial crossover, θa − → + and θp + → −",
            "sign of θa, θp in the first 2 s",
            m2,
            v2,
        ),
        _per(
            "Fig. 3: the torque oscillates with diminishing amplitude",
            "peak abs(τa), first vs last 2 s (holds if the last is below 10 %)",
            m3,
            v3,
        ),
    ]


def _fig4(cfg: ReproConfig, params: AcrobotParams, s: Data) -> list[Row]:
    """Sec. IV, Fig. 4: sections "Fig. 4" and "Other gain signs"."""
    f4, signs = s["fig4"], s["signs"]
    meas, verd, m2, v2 = {}, {}, {}, {}
    for v in VARIANT_NAMES:
        f = f4[v]["+x, 3 s"]
        fm = f4[v]["−x, 3 s"]
        meas[v] = (
            f"+x: joint 2° {_settles(f)}"
            f", θs 2° at the end {md.yes(f['window']['ths_2'])}; −x: joint 2° "
            f"{md.yes(fm['converged'])}"
        )
        verd[v] = md.verdict(f["converged"], _sign_alternatives(signs, v, "fig4"))
        fp = f4[v]["+x, persistent"]
        m2[v] = (
            f"max joint rate over the last 5 s {md.g(fp['rate_max'], 3)} rad/s; θp "
            f"[{md.deg(fp['thp_min'])}, {md.deg(fp['thp_max'])}]"
        )
        v2[v] = md.verdict(fp["rate_max"] < 0.05)
    return [
        _per(
            "Fig. 4: after 5 N at the tip for 3 s it settles back at upright",
            "simulation (+x; −x too), project criterion; sign study",
            meas,
            verd,
        ),
        _per(
            "Fig. 4: under a persistent push it settles in a posture balancing it",
            "5 N (+x) never removed: joint rates over the last 5 s",
            m2,
            v2,
        ),
    ]


def _goal(cfg: ReproConfig, params: AcrobotParams, s: Data) -> list[Row]:
    """The paper's goal reached by a designed controller: section "What brings ... upright"."""
    u = s["upright"]
    if not u.get("designs"):
        return []
    best, sets = u["best"], u["table"]
    lim = best["torque_limit"]
    m = f"{best['family']} (|τa| ≤ {md.g(lim if lim is not None else math.inf)} N m): " + "; ".join(
        f"{r['set']}: {md.pct(r['fraction'])}" for r in sets
    )
    ok = all(r["fraction"] >= 0.99 for r in sets)
    worst = min(r["fraction"] for r in sets)
    v = md.verdict(ok, partly=None if ok else f"{md.pct(worst)} on the hardest set")
    return [
        _per(
            "The goal, balance from any initial position or velocity, by a controller the "
            "project designs (the printed law alone never settles)",
            "committed design files; torus at rest, velocity slices, random 4-D states",
            dict.fromkeys(VARIANT_NAMES, m),
            dict.fromkeys(VARIANT_NAMES, v),
        )
    ]


#: The groups of claims in the order of the table: (rows from the sections' data, the keys of
#: the sections they read).
CLAIM_GROUPS: tuple[tuple[Callable[[ReproConfig, AcrobotParams, Data], list[Row]], tuple], ...] = (
    (_structure, ("model", "denominator")),
    (_fig2, ("fig2",)),
    (_kapitza, ("kapitza", "pendulum")),
    (_posture, ("claims_runs", "kapitza")),
    (_convergence, ("rest", "velocity", "horizon", "signs")),
    (_helicopter, ("line", "rest")),
    (_fig3, ("fig3", "signs")),
    (_fig4, ("fig4", "signs")),
    (_goal, ("upright",)),
)
#: Every section the claims table reads.
NEEDS: tuple[str, ...] = tuple(dict.fromkeys(k for _, keys in CLAIM_GROUPS for k in keys))

_HEADERS = [
    "claim (paper)",
    "how we tested it",
    "measured: literal",
    "measured: consistent",
    "verdict: literal",
    "verdict: consistent",
]


def section_claims(cfg: ReproConfig, params: AcrobotParams, s: dict[str, Section]) -> Section:
    """Every claim of the paper's sections II-IV, how it was tested, what was measured.

    ``s``: the other sections by key (at least :data:`NEEDS`). Verdicts by the rules of the
    module docstring.
    """
    data = {key: s[key].data for key in NEEDS}
    rows = [row for group, _ in CLAIM_GROUPS for row in group(cfg, params, data)]
    body = [
        "Verdict rules: 'holds' when the paper's setting meets the claim (convergence: the "
        "project's joint criterion, 2° and 0.05 rad/s held for 2 s; 'from any state': on at "
        "least 99 % of the grid); 'holds with another gain sign' names the sign patterns of "
        "the printed magnitudes that meet it (section 'Other gain signs'); 'partly' states "
        "what is true. Details in the sections below.",
        "",
        md.table(_HEADERS, rows),
    ]
    return Section(
        "claims",
        "Claims of the paper, tested",
        "\n".join(body),
        {},
        {"rows": rows, "headers": _HEADERS},
    )


SPEC = SectionSpec("claims", lambda ctx: section_claims(ctx.cfg, ctx.params, ctx.done), NEEDS)
