"""Section "Structural claims of sec. II", measured on the model and the controller.

τa = 0 at upright, eq. (17), the singularities of (16) and of the radial direction, the
coupling ``Mpa`` the paper assumes non-zero, the printed C coefficients (defect 3) and the
closed-loop linearisation at upright (defect 13), all by :mod:`acrobot.analysis.structure`.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..analysis.kapitza.fig2 import FIG2_GAINS
from ..analysis.structure import (
    coupling_zeros,
    eq17_error,
    linear_eigs,
    printed_c_errors,
    random_states,
    singularities,
    upright_equilibrium,
)
from ..controllers import ComSip
from ..controllers.com_sip import PAPER_GAINS
from ..params import AcrobotParams
from . import markdown as md
from .config import VARIANT_NAMES, ReproConfig
from .section import Section, SectionSpec

__all__ = ["eig_text", "section_model", "SPEC"]

_EIG_HEADERS = [
    "gains",
    "(Kpθ, Kdθ, Kpr, Kdr)",
    "variant",
    "eigenvalues [1/s]",
    "zero eigenvalues",
    "max real part",
]


def eig_text(ev: np.ndarray) -> str:
    """Eigenvalues as text, the exact zeros of :func:`linear_eigs` as "0"."""
    parts = []
    for e in ev:
        e = complex(e)
        im = f"{e.imag:+.3g}j" if abs(e.imag) > 1e-9 else ""
        parts.append(("0" if e == 0 else md.g(e.real, 4)) + im)
    return ", ".join(parts)


def _measure(
    cfg: ReproConfig, params: AcrobotParams, gain_sets: dict[str, tuple], h: float
) -> dict[str, Any]:
    """Every structural measurement, in the ``data`` of the section."""
    signs = [
        tuple(s * v for s, v in zip(sg, PAPER_GAINS, strict=True))
        for sg in itertools.product((1, -1), repeat=4)
    ]
    ctrls = (
        ComSip(params, gains=tuple(float(v) for v in g), variant=variant)
        for variant in VARIANT_NAMES
        for g in list(gain_sets.values()) + signs
    )
    data: dict[str, Any] = {}
    data["tau0"], data["acc0"] = upright_equilibrium(params, ctrls)
    data["n_gain_sets"] = len(gain_sets) + len(signs)
    xs = random_states(cfg.check_samples, 17)
    taus = np.random.default_rng(18).uniform(-50.0, 50.0, cfg.check_samples)
    data["eq17_err"], data["eq17_scale"] = eq17_error(params, xs, taus, h)
    data.update(singularities(params, cfg.den_n).to_dict())
    data["mpa_min"], data["mpa_zeros_deg"] = coupling_zeros(params)
    data.update(printed_c_errors(params, xs).to_dict())
    data["eig"] = {}
    for gname, g in gain_sets.items():
        for variant in VARIANT_NAMES:
            if gname.startswith("tuned") and variant not in gname:
                continue
            ctrl = ComSip(params, gains=tuple(float(v) for v in g), variant=variant)
            data["eig"][(gname, variant)] = linear_eigs(params, ctrl)
    return data


def _check_rows(cfg: ReproConfig, d: dict[str, Any], h: float) -> list[list[str]]:
    return [
        [
            "max abs(τa) at x = 0 over every gain set used",
            f"{md.g(d['tau0'])} N m",
            f"{d['n_gain_sets']} gain sets × 2 variants",
        ],
        [
            "max abs(q̈) at x = 0 with τa = 0",
            f"{md.g(d['acc0'])} rad/s²",
            "upright is an equilibrium",
        ],
        [
            "eq. (17) vs central difference of θ̇s along the flow",
            f"max error {md.g(d['eq17_err'])} rad/s² (max abs(θ̈s) {md.g(d['eq17_scale'])})",
            f"{cfg.check_samples} random states, random τa, h = {h:g} s",
        ],
        [
            "min rs over the configurations (denominator rs⁴ of (16))",
            f"{md.g(d['rs_min'], 6)} m (exact bound abs(k1 − k2) = {md.g(d['rs_min_exact'], 6)} m)",
            f"{cfg.den_n}² angle grid",
        ],
        ["min of hypot(A, P) (some joint always moves θs)", md.g(d["ap_min"]), "angle grid"],
        [
            "max abs(∂rs/∂q) with aligned links (θa = 0)",
            md.g(d["radial_aligned"]),
            "the radial singularity the paper avoids with virtual forces",
        ],
        [
            "min abs(Mpa) over θa; zeros",
            f"{md.g(d['mpa_min'])} kg m²; θa = "
            + ", ".join(f"{z:.2f}°" for z in d["mpa_zeros_deg"]),
            "the paper assumes Mpa ≠ 0",
        ],
        [
            "printed Cafx, Cafy vs Jx,y[a]/Maa",
            f"max rel. error {md.g(d['Ca_err'])}",
            f"{cfg.check_samples} random states",
        ],
        [
            "printed Cpfx, Cpfy (printed D) vs Jx,y[p]/Mpp",
            f"max rel. error {md.g(d['C_printed_err'])}",
            "defect 3",
        ],
        [
            "same with D's term 2 lp mp ma c(θa) times la (D = ms Mpp)",
            f"max rel. error {md.g(d['C_fixed_err'])}",
            "defect 3 corrected",
        ],
    ]


def section_model(
    cfg: ReproConfig, params: AcrobotParams, tuned: Mapping[str, Sequence[float]] | None = None
) -> Section:
    """Structural claims of sec. II, measured on the model and the controller.

    - τa at upright for every gain set used (and the plant's accelerations there with τ = 0);
    - eq. (17) against a central finite difference of θ̇s along the closed-loop flow;
    - the singularity of (16) (rs = 0) and whether A, P can both vanish;
    - the radial singularity at aligned links (∂rs/∂q = 0);
    - the coupling Mpa (the paper assumes it non-zero);
    - the printed C coefficients and D (defect 3) against ``Jᵀ / diag(M)``;
    - the closed-loop linearisation at upright.
    """
    gain_sets: dict[str, tuple[float, ...]] = {"printed": PAPER_GAINS, "Fig. 2": FIG2_GAINS}
    for variant, g in (tuned or {}).items():
        gain_sets[f"tuned ({variant})"] = tuple(g)
    h = 1e-5  # [s]: the step of eq17_error
    data = _measure(cfg, params, gain_sets, h)
    lin_rows = []
    for (gname, variant), (ev, zero) in data["eig"].items():
        lin_rows.append(
            [
                gname,
                md.gains(gain_sets[gname]),
                variant,
                eig_text(ev),
                int(zero.sum()),
                md.g(float(np.max(np.real(ev))), 3),
            ]
        )
    body = [
        "Measured on the point-mass model with the paper's values "
        f"(lp = {params.lp:g} m, la = {params.la:g} m, mp = {params.mp:g} kg, ma = "
        f"{params.ma:g} kg, g = {params.g:g} m/s²).",
        "",
        md.table(["check", "measured", "how"], _check_rows(cfg, data, h)),
        "",
        "Closed-loop linearisation at upright: eigenvalues of the central-difference Jacobian "
        "of the closed-loop vector field (`closed_loop_jacobian`) at steps 1e-5 and 1e-6; an "
        "eigenvalue below 1e-2 1/s that shrinks at least fivefold with the step is zero in "
        "truth (a double zero, which the differences split into a ± pair proportional to the "
        "step) and shown as 0.",
        "",
        md.table(_EIG_HEADERS, lin_rows),
    ]
    return Section("model", "Structural claims of sec. II", "\n".join(body), {}, data)


SPEC = SectionSpec(
    "model", lambda ctx: section_model(ctx.cfg, ctx.params, ctx.tuned), needs=("tune",)
)
