"""The Markdown report of ``ftc-cosim analyze``, written from ``analysis.json``'s content."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from co_sim.analysis.confirmations import DELAY_BOUND_KIND
from co_sim.analysis.plant_loop import scenario_plant
from co_sim.scenario.spec import scenario_from_dict
from ftc_component.axes import AXIS_NAMES, BODY_AXIS_NAMES
from ftc_component.vehicle import Vehicle
from ftc_component.vehicle.model import mass_matrix

__all__ = ["REPORT_FILE", "render_report", "write_report"]

REPORT_FILE = "report.md"
"""The report's file name in an analysis directory."""

_MODEL_NAMES = {
    "double_integrator": "double integrator behind a ZOH (SPEC sec. 6)",
    "linearised_plant": "linearised plant behind a ZOH",
    "continuous_linearisation": "linearised continuous loop",
    "linearised_plant_sampled": "linearised plant behind a ZOH, at the scenario's h",
}


def _num(value: Any, digits: int = 4) -> str:
    if value is None:
        return "inf"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return f"{value:.{digits}g}"


def _poles(pairs) -> str:
    parts = []
    for re, im in pairs:
        parts.append(
            f"{re:.3g}" if abs(im) < 1e-9 else f"{re:.3g} {'+' if im > 0 else '-'} {abs(im):.3g}j"
        )
    return ", ".join(parts)


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines


def _has_integral(analysis: Mapping[str, Any]) -> bool:
    """Whether the analysed gains have an integral term (``gains.Ki``, SPEC sec. 9)."""
    return any(k > 0.0 for k in analysis["gains"].get("Ki", []))


def _bound(analysis: Mapping[str, Any], kind: str, group: str, model: str) -> dict | None:
    for b in analysis["bounds"]:
        if (b["kind"], b["group"], b["model"]) == (kind, group, model):
            return b
    return None


def _summary(analysis: Mapping[str, Any]) -> list[str]:
    loop = analysis["linearised_plant_loop"]
    h = analysis["period_s"]
    k = analysis["model_error"]["hydro_scale"]
    lines = ["## Summary", ""]
    stable = "stable" if loop["stable"] else "UNSTABLE"
    lines.append(
        f"- At the scenario's h = {_num(h)} s and k = {_num(k)}, the linearised sampled loop "
        f"is {stable} (largest |z| = {_num(loop['spectral_radius']['all'], 5)})."
    )
    for group in ("translation", "rotation"):
        ideal = _bound(analysis, "max_period_no_delay", group, "double_integrator")
        real = _bound(analysis, "max_period_no_delay", group, "linearised_plant")
        lines.append(
            f"- Largest stable period, {group}: {_num(ideal['value'])} s for the double "
            f"integrator, {_num(real['value'])} s for the linearised plant."
        )
    for group in ("translation", "rotation"):
        ideal = _bound(analysis, DELAY_BOUND_KIND, group, "double_integrator")
        real = _bound(analysis, DELAY_BOUND_KIND, group, "linearised_plant")
        if ideal is not None and real is not None:
            lines.append(
                f"- Largest stable period with one step of command delay, {group}: "
                f"{_num(ideal['value'])} s for the double integrator, {_num(real['value'])} s "
                "for the linearised plant."
            )
    for group in ("translation", "rotation"):
        cont = _bound(analysis, "critical_model_factor", group, "continuous_linearisation")
        samp = _bound(analysis, "critical_model_factor", group, "linearised_plant_sampled")
        lines.append(
            f"- Critical model-error factor, {group}: k = {_num(cont['value'])} (continuous), "
            f"{_num(samp['value'])} (sampled at h)."
        )
    me = analysis["model_error"]
    lines.append(
        f"- With the scenario's k = {_num(k)} the linearised continuous loop is "
        f"{'stable' if me['stable'] else 'UNSTABLE'}."
    )
    items = analysis["confirmations"]
    if items:
        confirmed = sum(1 for c in items if c["confirmed"])
        agree = sum(
            1
            for c in items
            for run in (c["inside_run"], c["outside_run"])
            if run["agrees_with_linearised_plant"]
        )
        lines.append(
            f"- Co-simulation confirms {confirmed} of {len(items)} bounds; {agree} of "
            f"{2 * len(items)} runs behave as the linearised sampled loop predicts."
        )
    return lines + [""]


def _gain_section(analysis: Mapping[str, Any]) -> list[str]:
    kp, kv = analysis["gains"]["Kp"], analysis["gains"]["Kv"]
    integral = _has_integral(analysis)
    rows = []
    for i, axis in enumerate(AXIS_NAMES):
        step = analysis["step_response"][axis]
        ki = [_num(analysis["gains"]["Ki"][i])] if integral else []
        rows.append(
            [
                axis,
                _num(kp[i]),
                _num(kv[i]),
                *ki,
                _num(analysis["natural_frequency_rad_s"][axis]),
                _num(analysis["damping"][axis]),
                _poles(analysis["error_poles"][axis]),
                _num(step["rise_time_s"], 3),
                _num(step["settling_time_s"], 3),
                _num(step["overshoot_percent"], 3),
            ]
        )
    header = [
        "axis",
        "Kp (1/s^2)",
        "Kv (1/s)",
        *(["Ki (1/s^3)"] if integral else []),
        "wn (rad/s)",
        "zeta",
        "poles (1/s)",
        "rise (s)",
        "settling 2 % (s)",
        "overshoot (%)",
    ]
    lines = [
        "## Ideal error dynamics (Eq. 13, exact model, continuous time)",
        "",
        *_table(header, rows),
        "",
    ]
    if integral:
        lines += [
            "An axis with Ki > 0 integrates its error inside Eq. 16's bracket (SPEC sec. 9): "
            "its error obeys e^(3) + Kv e^(2) + Kp e^(1) + Ki e = 0, whose three roots are its "
            "poles (stable while Ki < Kp Kv); wn and zeta are those of Kp and Kv.",
            "",
        ]
    return lines


def _damping_time_constants(plant: Vehicle) -> str:
    """The plant's linear damping time constants, as the report states them."""
    mass = np.diag(mass_matrix(plant))
    with np.errstate(divide="ignore"):
        taus = np.where(plant.D_lin > 0.0, mass / plant.D_lin, np.inf)
    listed = ", ".join(
        f"{axis} {'inf' if not np.isfinite(t) else f'{t:.3g}'}"
        for axis, t in zip(BODY_AXIS_NAMES, taus, strict=True)
    )
    return f"time constants M_jj / D_lin_j = {listed} s (inf: no linear damping)"


def _sampled_section(analysis: Mapping[str, Any], plant: Vehicle) -> list[str]:
    h = analysis["period_s"]
    rows = [
        [
            axis,
            _num(analysis["max_period_s"]["no_delay"][axis]),
            _num(analysis["max_period_s"]["one_step_delay"][axis]),
            _num(analysis["spectral_radius"]["no_delay"][axis], 5),
            _num(analysis["spectral_radius"]["one_step_delay"][axis], 5),
        ]
        for axis in AXIS_NAMES
    ]
    law = (
        "the PD law (with the controller's rectangle-rule integral, z_k = z_{k-1} + h e_k, "
        "where Ki > 0)"
        if _has_integral(analysis)
        else "the PD law"
    )
    lines = [
        "## Sampled data (zero-order hold)",
        "",
        f"Double integrator `x_ddot = a` per axis under {law}, sampled at h (SPEC sec. 6):",
        "",
        *_table(
            [
                "axis",
                "h_max, no delay (s)",
                "h_max, 1-step delay (s)",
                f"radius at h = {_num(h)} s",
                "radius, 1-step delay",
            ],
            rows,
        ),
        "",
        "The linearised plant (see below) under the linearised control block, sampled "
        "with the same hold and no delay (as in the co-simulation), exact model:",
        "",
    ]
    rows = []
    for group in ("translation", "rotation"):
        ideal = _bound(analysis, "max_period_no_delay", group, "double_integrator")
        real = _bound(analysis, "max_period_no_delay", group, "linearised_plant")
        wn = "-" if real["wn"] is None else ", ".join(_num(w, 3) for w in real["wn"])
        rows.append([group, _num(ideal["value"]), _num(real["value"]), wn])
    lines += _table(
        [
            "group",
            "double integrator h_max (s)",
            "linearised plant h_max (s)",
            "wn used (rad/s, x y z roll pitch yaw)",
        ],
        rows,
    )
    ratios = {}
    for group in ("translation", "rotation"):
        ideal = _bound(analysis, "max_period_no_delay", group, "double_integrator")["value"]
        real = _bound(analysis, "max_period_no_delay", group, "linearised_plant")["value"]
        ratios[group] = None if ideal is None or real is None else real / ideal
    coupled = analysis["linearised_plant_loop"]["max_period_s"]["scenario_gains"]
    lines += [
        "",
        f"With the scenario's own gains the whole loop is stable up to h = {_num(coupled)} s. "
        "Each group's bound is computed with the other group's natural frequencies scaled "
        "(column 'wn used') so that it stays stable beyond the bound being probed.",
        "",
        "Why the two models differ: the control law cancels the damping and restoring "
        "forces with the velocity and pose sampled at t_k, but the command is held over "
        "[t_k, t_k + h) while the plant's damping acts on the changing velocity "
        f"({_damping_time_constants(plant)}). The double integrator leaves that dissipation "
        "out; the ratio of the "
        "linearised-plant bound to the double-integrator bound is "
        + ", ".join(f"{_num(ratios[g], 3)} for {g}" for g in ratios)
        + ".",
        "",
    ]
    delayed = analysis["linearised_plant_loop"].get("max_period_one_step_delay_s")
    if delayed is not None:
        rows = []
        for group in ("translation", "rotation"):
            ideal = _bound(analysis, DELAY_BOUND_KIND, group, "double_integrator")
            real = _bound(analysis, DELAY_BOUND_KIND, group, "linearised_plant")
            wn = "-" if real["wn"] is None else ", ".join(_num(w, 3) for w in real["wn"])
            rows.append([group, _num(ideal["value"]), _num(real["value"]), wn])
        lines += [
            "With one step of command delay (the command computed at t_k drives the plant over "
            "[t_{k+1}, t_{k+2}), as a Jacobi master couples it):",
            "",
            *_table(
                [
                    "group",
                    "double integrator h_max (s)",
                    "linearised plant h_max (s)",
                    "wn used (rad/s, x y z roll pitch yaw)",
                ],
                rows,
            ),
            "",
            f"With the scenario's own gains: h = {_num(delayed['scenario_gains'])} s.",
            "",
        ]
    return lines


def _model_error_section(analysis: Mapping[str, Any]) -> list[str]:
    me = analysis["model_error"]
    integral = _has_integral(analysis)
    rows = []
    for axis in AXIS_NAMES:
        coeff = me["axis_coefficients"][axis]
        ki = [_num(coeff.get("Ki_eff", 0.0))] if integral else []
        rows.append(
            [
                axis,
                _num(analysis["critical_model_factor"][axis]),
                _num(analysis["critical_model_factor_closed_form"][axis]),
                _num(coeff["Kv_eff"]),
                _num(coeff["Kp_eff"]),
                *ki,
            ]
        )
    k = me["hydro_scale"]
    lines = [
        "## Model error (controller's M_A, C_A, D scaled by k)",
        "",
        *_table(
            [
                "axis",
                "critical k (numeric)",
                "critical k (closed form)",
                f"Kv_eff at k = {_num(k)} (1/s)",
                f"Kp_eff at k = {_num(k)} (1/s^2)",
                *([f"Ki_eff at k = {_num(k)} (1/s^3)"] if integral else []),
            ],
            rows,
        ),
        "",
        *(
            [
                "With Ki > 0 an axis is lost when Routh's Kv_eff Kp_eff > Ki_eff fails: the "
                "closed form is 1 + (Kv - Ki / Kp) / (beta - alpha Kv), below the factor "
                "without the integral term.",
                "",
            ]
            if integral
            else []
        ),
        f"Coupled 12-state loop: critical k = {_num(analysis['critical_model_factor_coupled'])}"
        f" (searched up to {_num(analysis['model_factor_cap'])}; inf = stable up to the cap). "
        "Sampled at the scenario's h, per group: "
        + ", ".join(
            f"{g} {_num(analysis['linearised_plant_loop']['critical_model_factor'][g])}"
            for g in ("translation", "rotation")
        )
        + ".",
        "",
    ]
    motion = analysis.get("model_error_in_motion")
    if motion:
        per_axis = ", ".join(
            f"{axis} {_num(motion['critical_model_factor_closed_form'][axis])}"
            for axis in AXIS_NAMES
        )
        lines += [
            f"Moving on the circle at {_num(motion['speed_m_s'], 3)} m/s (the quadratic damping "
            f"and C_A of the motion, {motion['phases']} points of the lap): critical k per axis "
            f"(closed form, least over the lap) {per_axis}; coupled loop at the least point "
            f"(t = {_num(motion['worst_phase_time_s'], 3)} s) "
            f"{_num(motion['critical_model_factor_coupled'])}. With k = {_num(k)} it is "
            f"{'stable' if motion['stable'] else 'UNSTABLE'}"
            + ("" if motion["worst_phase_within_limits"] else " (the thrust there is at a limit)")
            + ".",
            "",
        ]
    return lines


def _margins_section(analysis: Mapping[str, Any]) -> list[str]:
    integral = _has_integral(analysis)
    rows = []
    for axis in AXIS_NAMES:
        m = analysis["margins"][axis]
        lower = [_num(m.get("lower_gain_margin", 0.0))] if integral else []
        rows.append(
            [
                axis,
                _num(m["gain_margin"]),
                _num(m["gain_margin_db"], 3),
                *lower,
                _num(m["phase_margin_deg"], 3),
                _num(m["crossover_rad_s"]),
                _num(m["delay_margin_s"]),
            ]
        )
    lines = [
        f"## Loop margins at h = {_num(analysis['period_s'])} s (broken at the plant input)",
        "",
        *_table(
            [
                "axis",
                "gain margin",
                "gain margin (dB)",
                *(["lower gain margin"] if integral else []),
                "phase margin (deg)",
                "crossover (rad/s)",
                "delay margin (s)",
            ],
            rows,
        ),
        "",
    ]
    if integral:
        lines += [
            "With Ki > 0 the loop is conditionally stable: its phase starts at -270 deg, so "
            "it stays stable only while its gain does not fall below the lower gain margin "
            "either (Ki / (Kp Kv) in continuous time; 0: no such limit).",
            "",
        ]
    return lines


def _plant_section(analysis: Mapping[str, Any]) -> list[str]:
    plant = analysis["plant_linearization"]
    python_model = f"the Python model of {plant.get('vehicle', 'the vehicle')}"
    source = (
        f"the plant FMU's Model Exchange interface (FMI {plant['fmi_version']}.0)"
        if plant["source"] == "fmu"
        else python_model
    )
    lines = [
        "## Plant linearisation",
        "",
        f"The plant was linearised from {source} at rest at eta0 = "
        f"[{', '.join(f'{x:.4g}' for x in plant['operating_point'])}] (m, rad) under the hold "
        f"thrust [{', '.join(f'{x:.3g}' for x in plant['thrust0_N'])}] N, by central "
        f"differences ({plant['step_rule']}); {len(plant['states'])} states.",
    ]
    agreement = plant.get("python_agreement")
    if agreement:
        lines.append(
            "Against the Python model's linearisation: max |dA| / max |A| = "
            f"{agreement['A_max_abs_diff_over_max_abs']:.2e}, max |dB| / max |B| = "
            f"{agreement['B_max_abs_diff_over_max_abs']:.2e}."
        )
    return lines + [""]


def _confirmation_section(analysis: Mapping[str, Any]) -> list[str]:
    items = analysis["confirmations"]
    lines = ["## Confirmation by co-simulation", ""]
    if not items:
        return lines + ["Not run (`--no-confirm`).", ""]
    method = analysis["confirmation_method"]
    lines += [
        f"Plant: {method['plant']}. Probes: inside = {method['inside']}; outside = "
        f"{method['outside']}.",
        "",
        f"- Scenario: {method['scenario']}.",
        f"- Error norm: {method['error_norm']}.",
        f"- Unstable: {method['unstable']}. Stable: {method['stable']}.",
        f"- Isolation: {method['isolation']}.",
        f"- Duration: {method['duration']}.",
        "",
    ]
    rows = []
    for c in items:
        runs = []
        for key in ("inside_run", "outside_run"):
            r = c[key]
            runs.append(
                f"{_num(r['value'])}: {r['verdict']} (peak {_num(r['peak_ratio'], 3)}x, "
                f"end {_num(r['final_ratio'], 3)}x, {r['steps']} steps)"
            )
        agree = all(c[key]["agrees_with_linearised_plant"] for key in ("inside_run", "outside_run"))
        rows.append(
            [
                c["bound"],
                c["group"],
                _MODEL_NAMES.get(c["model"], c["model"]),
                _num(c["value"]),
                runs[0],
                runs[1],
                "yes" if c["confirmed"] else "**no**",
                "yes" if agree else "**no**",
            ]
        )
    lines += _table(
        [
            "bound",
            "group",
            "predicted by",
            "value",
            "just inside",
            "just outside",
            "confirmed",
            "runs as the linearised plant loop predicts",
        ],
        rows,
    )
    if any(not c["confirmed"] for c in items):
        lines += [
            "",
            "A bound that is not confirmed is one whose model leaves out what the "
            "co-simulated loop has (see 'Why the two models differ'); each of its runs is "
            "still checked against the linearised sampled loop in the last column.",
        ]
    for note in analysis.get("notes", []):
        lines += ["", f"Note: {note}"]
    return lines + [""]


def _tracking_section(analysis: Mapping[str, Any]) -> list[str]:
    tracking = analysis.get("tracking_prediction")
    if not tracking:
        return []
    return [
        "## Tracking error left by the model error",
        "",
        f"At k = {_num(tracking['hydro_scale'])} over the run's {tracking['steps']} steps: "
        f"position error RMS {_num(1e3 * tracking['position_error_rms_m'], 3)} mm, max "
        f"{_num(1e3 * tracking['position_error_max_m'], 3)} mm; attitude error RMS "
        f"{_num(tracking['attitude_error_rms_deg'], 3)} deg, max "
        f"{_num(tracking['attitude_error_max_deg'], 3)} deg ({tracking['model']})."
        + (f" Note: {tracking['integral_term']}." if tracking.get("integral_term") else ""),
        "",
    ]


def _mm(value: float | None) -> str:
    return "-" if value is None else f"{_num(1e3 * value, 3)} mm"


def _tracking_dynamics_section(analysis: Mapping[str, Any]) -> list[str]:
    dynamics = analysis.get("tracking_error_dynamics")
    if not dynamics:
        return []
    lines = [
        f"## Tracking error along the reference ({dynamics['kind']})",
        "",
        f"Predicted ({dynamics['model']}): position error RMS "
        f"{_mm(dynamics['position_error_rms_m'])}, max {_mm(dynamics['position_error_max_m'])}"
        + (
            f"; cross-track RMS {_mm(dynamics['cross_track_rms_m'])}, max "
            f"{_mm(dynamics['cross_track_max_m'])}"
            if "cross_track_rms_m" in dynamics
            else ""
        )
        + ".",
        "",
    ]
    for phase in dynamics["authority"]["phases"]:
        state = "within" if phase["within"] else "EXCEEDS"
        ratio = phase.get("worst_ratio")
        where = (
            f", worst |F_i| / limit_i = {_num(ratio, 3)} (thruster {phase['worst_thruster']} at "
            f"t = {_num(phase['worst_time_s'], 5)} s)"
            if ratio is not None
            else f": {phase['reason']}"
        )
        lines.append(f"- authority {phase['label']}: {state}{where}")
    lines.append("")
    check = analysis.get("tracking_confirmation")
    if check and "ratio" in check:
        theirs = check["co_simulated"]
        lines += [
            f"Co-simulated ({check['method']}): position error RMS "
            f"{_mm(theirs['position_error_rms_m'])}"
            + (
                f", cross-track RMS {_mm(theirs['cross_track_rms_m'])}"
                if "cross_track_rms_m" in theirs
                else ""
            )
            + "; predicted / co-simulated: "
            + ", ".join(
                f"{k} {'-' if v is None else _num(v, 4)}" for k, v in check["ratio"].items()
            )
            + f"; {'confirmed' if check['confirmed'] else 'NOT confirmed'} "
            f"(factor {_num(check['factor'])}).",
            "",
        ]
    return lines


def render_report(analysis: Mapping[str, Any]) -> str:
    """The Markdown report of an analysis (the dict ``analysis.json`` holds)."""
    vehicle = scenario_plant(scenario_from_dict(dict(analysis["scenario_config"])))
    lines = [
        f"# Linear stability analysis: {analysis['scenario']}",
        "",
        f"Control period h = {_num(analysis['period_s'])} s, model-error factor k = "
        f"{_num(analysis['model_error']['hydro_scale'])}, healthy thrusters (Psi = I), "
        "task x = eta (m = 6). Generated by `ftc-cosim analyze` "
        f"{analysis['package_version']}; every number is in `analysis.json`.",
        "",
        *_summary(analysis),
        *_gain_section(analysis),
        *_sampled_section(analysis, vehicle),
        *_model_error_section(analysis),
        *_margins_section(analysis),
        *_tracking_section(analysis),
        *_tracking_dynamics_section(analysis),
        *_plant_section(analysis),
        *_confirmation_section(analysis),
        "## Figures",
        "",
    ]
    lines += [f"- `{name}`" for name in analysis.get("figures", [])]
    return "\n".join(lines) + "\n"


def write_report(analysis: Mapping[str, Any], path: Path) -> Path:
    """Write :func:`render_report` to ``path``."""
    path = Path(path)
    path.write_text(render_report(analysis), encoding="utf-8")
    return path
