"""Report section 4: singularities of the task Jacobian (paper, Sections IV and VI, Proposition 1).

Measured, with the conventions of :mod:`stereotrack.analysis.singularity` (world = robot base,
c = 1 + y3, k = 1/|p - x|):

* E (eq 20, with 1/|p - x| on the S(y)^2 block, where eq 17 puts it) built straight from its
  definition, dPsi/dy of eq 16 times [k S(y)^2, S(y)], over seeded random lines of sight and
  distances, and along lines of sight closing on the projection point: both singular values,
  their ratio (1 means rank 2 with condition number 1) and 2 sqrt(1 + k^2)/c, their predicted
  common value;
* Jt = E N J for random (q, p): sigma_min(Jt) >= sigma_E sigma_min(J) (so full-rank J gives
  rank-2 Jt, Section VI);
* p_s of eq 26 at named rank-5 configurations of the KR 16-2 and at those the seeded search
  finds, with sigma_min(Jt) at p_s and at p_s moved by 1 cm, q_s moved by 0.01 rad;
* the converse of Proposition 1, which the paper says does not hold: at every p_s found, and for
  random rank-5 Jacobians (n = 5, 6, 7) whose left null vector has nu1 orthogonal to nu2;
* sigma_min(Jt) along lines through p_s (the figure): it grows linearly with the distance.
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import numpy as np

from stereotrack.analysis.projection_point import eq32_limit
from stereotrack.analysis.singularity import (
    singular_view_point,
    task_jacobian_singular_values,
    verify_singular_view_point,
    view_matrix,
)
from stereotrack.analysis.singularity_checks import (
    converse_trials,
    direct_view_matrices,
    factored_condition,
    factored_rank_ratios,
    forearm_miss_m,
    isolation_profile,
    jt_bound_ratio,
    shoulder_singular_q,
    unit_y,
)
from stereotrack.analysis.singularity_search import (
    SingularConfiguration,
    find_singular_configurations,
)
from stereotrack.errors import TaskUndefinedError
from stereotrack.report.section import Section, Size, markdown_table
from stereotrack.robot import Robot, load_robot

__all__ = ["NAMED_DEG", "converse_trials", "direct_view_matrices", "isolation_profile", "run"]

_ELBOW_A3_DEG = -math.degrees(math.atan2(0.035, 0.67))  # wrist centre on the line L23

NAMED_DEG: dict[str, tuple[float, ...]] = {
    "elbow (A3 = -2.99 deg)": (20.0, -60.0, _ELBOW_A3_DEG, 40.0, 50.0, 10.0),
    "wrist A5 = 0, A4 = 90": (30.0, -100.0, 40.0, 90.0, 0.0, 20.0),
    "wrist A5 = 0, A4 = 0, p_s ahead": (130.0, -148.6, 77.2, 0.0, 0.0, 30.0),
    "wrist A5 = 0, A4 = 0, home": (0.0, -90.0, 90.0, 0.0, 0.0, 0.0),
    "wrist A5 = 0, A4 = 30": (0.0, -90.0, 90.0, 30.0, 0.0, 0.0),
    "regular": (10.0, -80.0, 100.0, 20.0, 30.0, 40.0),
}
"""Configurations [deg] named in the table; the shoulder one is found by bisection (A2)."""

_FIGURE = ("elbow (A3 = -2.99 deg)", "shoulder (W on axis 1)", "wrist A5 = 0, A4 = 90",
           "wrist A5 = 0, A4 = 0, p_s ahead")
_RANK1_REL = 1e-10  # sigma_min/sigma_max below this: rank 1 at rounding level


def _rank_of_E(n: int, rng: np.random.Generator) -> tuple[list[tuple[object, ...]], dict]:
    """E from its definition over random lines of sight, then closing on the projection point:
    (label, min 1 + y3, min sigma_min, max condition, max |sigma/predicted - 1|, max condition
    of the factored E~) rows, and the key numbers."""
    y = rng.normal(size=(n, 3))
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    d = rng.uniform(0.2, 5.0, n)
    s = np.linalg.svd(direct_view_matrices(y, d), compute_uv=False)
    predicted = 2.0 * np.sqrt(1.0 + 1.0 / d**2) / (1.0 + y[:, 2])
    cond = s[:, 0] / s[:, 1]
    err = float(np.abs(s / predicted[:, None] - 1.0).max())
    f_cond = [factored_condition(y, d)]
    rows: list[tuple[object, ...]] = [(f"{n} random y, d in [0.2, 5] m",
                                       float((1.0 + y[:, 2]).min()), float(s[:, 1].min()),
                                       float(cond.max()), err, f_cond[0])]
    near: dict[int, tuple[float, float]] = {}
    for e in range(1, 17):
        c = 10.0**-e
        ys = np.array([unit_y(c, th) for th in (0.0, 0.7, 2.0, 4.0)])
        ds = np.full(len(ys), 1.5)
        sn = np.linalg.svd(direct_view_matrices(ys, ds), compute_uv=False)
        c_achieved = 1.0 + ys[:, 2]
        pred = 2.0 * np.sqrt(1.0 + 1.0 / ds**2) / c_achieved
        near[e] = (float((sn[:, 0] / sn[:, 1]).max()), float(np.abs(sn / pred[:, None]
                                                                    - 1.0).max()))
        f_cond.append(factored_condition(ys, ds))
        if e in (2, 6, 10, 12, 14, 16):
            rows.append((f"1 + y3 = 1e-{e}, 4 angles, d = 1.5 m", float(c_achieved.min()),
                         float(sn[:, 1].min()), near[e][0], near[e][1], f_cond[-1]))
    try:
        view_matrix(np.array([0.0, 0.0, -1.0]), 1.5)
        at_pp = "defined"
    except TaskUndefinedError:
        at_pp = "undefined (TaskUndefinedError)"
    sf = min(float(np.linalg.svd(eq32_limit(th, 1.5), compute_uv=False)[-1])
             for th in np.linspace(0, np.pi, 7))
    numbers = {"E_random_samples": n, "E_condition_max_random": float(cond.max()),
               "E_singular_value_formula_error_max": err,
               "E_condition_max_to_1e-10": max(v[0] for e, v in near.items() if e <= 10),
               "E_condition_max_to_1e-16": max(v[0] for v in near.values()),
               "factored_E_condition_max": max(f_cond),
               "E_at_projection_point": at_pp,
               "factored_E_sigma_min_at_projection_point": sf}
    return rows, numbers


def _fmt(v: np.ndarray, digits: int) -> str:
    return ", ".join(f"{x:.{digits}f}" for x in v)


def _named(robot: Robot) -> tuple[list[tuple[object, ...]], dict[str, np.ndarray]]:
    configs: dict[str, np.ndarray] = {}
    for i, (name, q_deg) in enumerate(NAMED_DEG.items()):
        if i == 1:
            configs["shoulder (W on axis 1)"] = shoulder_singular_q(robot)
        configs[name] = np.radians(q_deg)
    rows: list[tuple[object, ...]] = []
    for name, q in configs.items():
        sv = singular_view_point(robot, q)
        if sv.view_point_m is None:
            rows.append((name, _fmt(np.degrees(q), 2), sv.jacobian_rank,
                         None if math.isnan(sv.cos_nu1_nu2) else sv.cos_nu1_nu2,
                         f"none: {sv.reason}", None, None, None, None, None))
            continue
        ch = verify_singular_view_point(robot, q, sv.view_point_m)
        at = None if math.isnan(ch.sigma_min_at_view_point) else ch.sigma_min_at_view_point
        rows.append((name, _fmt(np.degrees(q), 2), sv.jacobian_rank, sv.cos_nu1_nu2,
                     _fmt(sv.view_point_m, 4), sv.distance_m, ch.y3_at_view_point,
                     at if at is not None else "undefined (y3 = -1)",
                     ch.sigma_min_perturbed_p_min, ch.sigma_min_perturbed_q_min))
    return rows, configs


def _search_tables(found: list[SingularConfiguration]) -> tuple[str, dict]:
    kinds = Counter(c.kind for c in found)
    summary = []
    for kind in sorted(kinds):
        cs = [c for c in found if c.kind == kind]
        defined = [c for c in cs if not math.isnan(c.sigma_min_at_view_point)]
        ratio = max((c.sigma_min_at_view_point / c.sigma_max_at_view_point for c in defined),
                    default=None)
        summary.append((kind, len(cs), len(defined), len(cs) - len(defined),
                        sum(c.y3_at_view_point > 0 for c in cs), ratio,
                        min(c.sigma_min_perturbed_p_min for c in cs),
                        min(c.sigma_min_perturbed_q_min for c in cs)))
    wrist = [c for c in found if c.kind == "wrist"]
    a4 = np.array([math.degrees(c.q_rad[3]) for c in wrist])
    r4 = np.abs(a4) % 180.0
    at_90 = int(np.sum(np.abs(r4 - 90.0) < 1e-6))
    at_0 = int(np.sum(np.minimum(r4, 180.0 - r4) < 1e-6))
    reps: list[SingularConfiguration] = []
    seen: Counter[tuple[str, str]] = Counter()
    for c in found:
        where = "ahead" if c.y3_at_view_point > 0 else (
            "projection point" if math.isnan(c.sigma_min_at_view_point) else "behind")
        if seen[(c.kind, where)] < 1:
            seen[(c.kind, where)] += 1
            reps.append(c)
    rows = [(c.kind, _fmt(np.degrees(c.q_rad), 2), _fmt(c.view_point_m, 3), c.distance_m,
             c.y3_at_view_point, None if math.isnan(c.sigma_min_at_view_point)
             else c.sigma_min_at_view_point, c.sigma_min_perturbed_p_min,
             c.sigma_min_perturbed_q_min) for c in reps[:12]]
    text = (markdown_table(["kind", "found", "Jt defined at p_s",
                            "p_s straight behind (Jt undefined)", "p_s ahead (y3 > 0)",
                            "max sigma_min/sigma_max at p_s",
                            "min sigma_min, p_s + 1 cm", "min sigma_min, q_s + 0.01 rad"],
                           summary)
            + f"\n\nOf the {len(wrist)} pure wrist singularities (A5 = 0), {at_90} have A4 = "
            f"+-90 deg (mod 180), {at_0} A4 = 0 or 180 deg, the other {len(wrist) - at_90 - at_0}"
            " have the forearm through the point where L23 crosses axis 1. Representatives "
            "(one per kind and position of p_s):\n\n"
            + markdown_table(["kind", "q_s [deg]", "p_s [m]", "|p_s - x| [m]", "y3 at p_s",
                              "sigma_min(Jt) at p_s", "min sigma_min, p_s + 1 cm",
                              "min sigma_min, q_s + 0.01 rad"], rows))
    defined = [c for c in found if not math.isnan(c.sigma_min_at_view_point)]
    numbers = {
        "search_found": len(found), "search_kinds": dict(kinds),
        "search_defined": len(defined), "search_projection_point": len(found) - len(defined),
        "search_wrist_a4_90": at_90, "search_wrist_a4_0": at_0,
        "sigma_ratio_at_view_point_max": max(
            (c.sigma_min_at_view_point / c.sigma_max_at_view_point for c in defined),
            default=float("nan")),
        "sigma_min_perturbed_p_min": min((c.sigma_min_perturbed_p_min for c in found),
                                         default=float("nan")),
        "sigma_min_perturbed_q_min": min((c.sigma_min_perturbed_q_min for c in found),
                                         default=float("nan")),
        "distance_at_min_perturbed_p_m": min(found, key=lambda c: c.sigma_min_perturbed_p_min
                                             ).distance_m if found else float("nan"),
        "converse_counterexamples": sum(c.sigma_min_at_view_point / c.sigma_max_at_view_point
                                        > _RANK1_REL for c in defined),
    }
    return text, numbers


def _figure(robot: Robot, configs: dict[str, np.ndarray], out_dir: Path, n_offsets: int
            ) -> tuple[Path, dict[str, float]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    offsets = np.logspace(-10, 0, n_offsets)
    rng = np.random.default_rng(4)
    slopes: dict[str, float] = {}
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    fit = (offsets >= 1e-8) & (offsets <= 1e-3)
    for i, name in enumerate(_FIGURE):
        q = configs[name]
        sv = singular_view_point(robot, q)
        if sv.view_point_m is None:
            continue
        p_s = sv.view_point_m
        at = task_jacobian_singular_values(robot, q, p_s)
        label = f"{name}: {at[-1]:.1g} at p_s" if at is not None else name
        directions = {"random direction": rng.normal(size=3),
                      "along the line of sight": p_s - sv.x_world_m}
        for ax, (title, u) in zip(axes, directions.items(), strict=True):
            for sign, ls in ((1.0, "-"), (-1.0, "--")):
                prof = isolation_profile(robot, q, p_s, sign * u, offsets)
                ax.loglog(offsets, prof, ls, color=f"C{i}", lw=1.2,
                          label=label if (sign > 0 and ax is axes[0]) else None)
                ok = fit & np.isfinite(prof) & (prof > 0)
                slopes[f"{name} / {title} / {'+' if sign > 0 else '-'}"] = float(
                    np.polyfit(np.log(offsets[ok]), np.log(prof[ok]), 1)[0])
            ax.set_title(f"p = p_s + t u, u {title}")
    for ax in axes:
        ax.loglog(offsets, offsets, ":", color="k", lw=0.8, label="slope 1" if ax is axes[0]
                  else None)
        ax.set_xlabel("|t| [m]  (solid t > 0, dashed t < 0)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("sigma_min(Jt(q_s, p))")
    axes[0].legend(fontsize=7, loc="lower right")
    fig.suptitle("the singular view point p_s of eq 26 is isolated: sigma_min grows like |p - p_s|")
    fig.tight_layout()
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "singular_view_point_isolation.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path, slopes


def run(out_dir: Path, size: Size = "full") -> Section:
    full = size == "full"
    robot = load_robot("kr16_2")
    rng = np.random.default_rng(0)
    e_rows, e_num = _rank_of_E(100_000 if full else 5_000, rng)
    jt_bound = jt_bound_ratio(robot, 2_000 if full else 100, rng)
    named_rows, configs = _named(robot)
    n_samples = 64 if full else 2
    found = find_singular_configurations(robot, n_samples=n_samples, seed=0)
    search_text, s_num = _search_tables(found)
    elbow_a3 = sorted({round(math.degrees(c.q_rad[2]), 4) for c in found if c.kind == "elbow"})
    other_wrist = [c for c in found if c.kind == "wrist"
                   and abs(abs(math.degrees(c.q_rad[3])) % 90.0 - 45.0) < 45.0 - 1e-6]
    forearm_miss = max((forearm_miss_m(robot, c.q_rad) for c in other_wrist), default=0.0)
    n_conv = 3000 if full else 150
    conv = converse_trials(n_conv, seed=1)
    control = converse_trials(n_conv, seed=2, orthogonal=False)
    pp = [c for c in found if math.isnan(c.sigma_min_at_view_point)]
    pp_ratios = [factored_rank_ratios(robot, c.q_rad, c.view_point_m) for c in pp]
    pp_task = max((r[0] for r in pp_ratios), default=float("nan"))
    pp_limit = max((r[1] for r in pp_ratios), default=float("nan"))
    pp_c_max = max((1.0 + c.y3_at_view_point for c in pp), default=float("nan"))
    fig, slopes = _figure(robot, configs, out_dir, 41 if full else 11)

    named_num = {str(r[0]): r[7] if isinstance(r[7], float) else None for r in named_rows}
    numbers = {
        **e_num, "Jt_bound_min": jt_bound, **s_num,
        "search_samples": n_samples, "elbow_A3_deg": elbow_a3,
        "wrist_other_forearm_miss_m": forearm_miss, "wrist_other_count": len(other_wrist),
        "converse_random_trials": int(np.isfinite(conv).sum()),
        "converse_random_ratio_max": float(np.nanmax(conv)),
        "control_random_ratio_min": float(np.nanmin(control)),
        "factored_task_ratio_at_projection_view_points_max": pp_task,
        "factored_limit_ratio_at_projection_view_points_max": pp_limit,
        "one_plus_y3_at_projection_view_points_max": pp_c_max,
        "isolation_slope_min": min(slopes.values()), "isolation_slope_max": max(slopes.values()),
        "named_sigma_min_at_view_point": named_num,
    }
    converse_holds = (s_num["converse_counterexamples"] == 0
                      and numbers["converse_random_ratio_max"] < _RANK1_REL
                      and not pp_task > _RANK1_REL)
    agrees = bool(
        e_num["E_condition_max_random"] < 1.0 + 1e-9
        and e_num["E_singular_value_formula_error_max"] < 1e-9
        and e_num["E_condition_max_to_1e-10"] < 1.0 + 1e-6
        and e_num["factored_E_condition_max"] < 1.0 + 1e-9
        and e_num["factored_E_sigma_min_at_projection_point"] > 1.0
        and jt_bound >= 1.0 - 1e-9
        and s_num["search_found"] >= 8 and s_num["search_defined"] >= 5
        and s_num["sigma_ratio_at_view_point_max"] < _RANK1_REL
        and s_num["sigma_min_perturbed_q_min"] > 1e-4
        and s_num["sigma_min_perturbed_p_min"] > 1e-8
        and 0.95 < numbers["isolation_slope_min"] and numbers["isolation_slope_max"] < 1.05
        and numbers["control_random_ratio_min"] > 1e-8)
    measured = "\n\n".join([
        "E (eq 20 with 1/|p - x| on the S(y)^2 block; eq 21 as printed puts it on the S(y) "
        "block, which does not give Jt) built from its definition, dPsi/dy of eq 16 times "
        "[k S(y)^2, S(y)]. Its two singular values should both equal 2 sqrt(1 + k^2)/(1 + y3):",
        markdown_table(["lines of sight", "min 1 + y3", "min sigma_min(E)", "max sigma_max/"
                        "sigma_min", "max |sigma / (2 sqrt(1 + k^2)/(1 + y3)) - 1|",
                        "max condition of E~ = (1 + y3) E"], e_rows),
        "Closing on the projection point, the directly computed E drifts from the predicted "
        "singular values and, below 1 + y3 of about 1e-13, from condition 1: that is rounding "
        "in 1 + y3 (relative error about 1e-16/(1 + y3)), not a loss of rank; E~ computed "
        "without the cancellation keeps condition 1 to rounding all the way.",
        f"At y3 = -1 itself E is {e_num['E_at_projection_point']}; the factored E~ = (1 + y3) E "
        f"(eq 32) stays rank 2 there (sigma_min >= "
        f"{e_num['factored_E_sigma_min_at_projection_point']:.4g} over the approach angles). "
        f"Section VI, full-rank J gives rank-2 Jt: over random (q, p), min sigma_min(Jt) / "
        f"(sigma_E sigma_min(J)) = {jt_bound:.4g} (>= 1 by Jt Jt^T >= sigma_E^2 sigma_min(J)^2 I).",
        "p_s of eq 26 (`stereotrack.analysis.singular_view_point`, also `stereotrack singularity "
        "--q-deg ... --json`) at named configurations; sigma_min(Jt) at p_s, and its smallest "
        "value over 16 random directions with p_s moved 1 cm or q_s moved 0.01 rad:",
        markdown_table(["configuration", "q [deg]", "rank J", "cos(nu1, nu2)", "p_s [m]",
                        "|p_s - x| [m]", "y3 at p_s", "sigma_min(Jt) at p_s",
                        "min sigma_min, p_s + 1 cm", "min sigma_min, q_s + 0.01 rad"],
                       named_rows),
        f"The seeded search (`find_singular_configurations`, {n_samples} random starts, seed 0: "
        f"roots of det J along each joint, then continuation along the singular set to "
        f"nu1 . nu2 = 0) found {s_num['search_found']} configurations with a p_s:",
        search_text,
        f"Elbow singularities found at A3 = {elbow_a3} deg; the {len(other_wrist)} wrist ones "
        f"with A4 not a multiple of 90 deg have the forearm axis within {forearm_miss:.2g} m of "
        "the crossing of L23 and axis 1. The smallest sigma_min with p_s moved 1 cm "
        f"({s_num['sigma_min_perturbed_p_min']:.2g}) belongs to a p_s "
        f"{s_num['distance_at_min_perturbed_p_m']:.3g} m from the camera; sigma_min grows "
        "linearly with the offset (figure).",
        f"The converse (the paper: \"does not go both ways\"): at all {s_num['search_defined']} "
        f"found configurations where Jt is defined at p_s, sigma_min/sigma_max at p_s is at most "
        f"{s_num['sigma_ratio_at_view_point_max']:.2g} ({s_num['converse_counterexamples']} "
        f"counterexamples); for {numbers['converse_random_trials']} random cameras with random "
        f"rank-5 J (n = 5, 6, 7) whose nu1 is orthogonal to nu2, at most "
        f"{numbers['converse_random_ratio_max']:.2g}; the control, eq 26 applied with nu1 not "
        f"orthogonal to nu2, gives at least {numbers['control_random_ratio_min']:.2g}. Where p_s "
        f"is (within 1 + y3 <= {pp_c_max:.1g} of) straight behind the camera "
        f"({s_num['search_projection_point']} found) Jt is undefined (below 1e-8), but the "
        "factored Jt~ = E~ N J that eq 30 uses is rank 1 there: sigma_min/sigma_max of the "
        "factored task's Jt~ at most "
        f"{pp_task:.2g}, and of E~lim(theta) N J for 12 approach angles theta of eq 32 at most "
        f"{pp_limit:.2g} (O(sqrt(1 + y3)) where p_s is not exactly behind).",
        f"Figure: sigma_min(Jt) along lines through p_s; the log-log slope over 1e-8..1e-3 m is "
        f"{numbers['isolation_slope_min']:.4f} to {numbers['isolation_slope_max']:.4f}.",
    ])
    if agrees and converse_holds:
        verdict = (
            "agrees with Sections IV and VI and Proposition 1: E has rank 2 with condition number "
            f"1 (to {e_num['E_condition_max_random'] - 1:.1g} over random lines of sight, and so "
            "has E~ up to the projection point), is undefined only at the projection point; "
            f"each of the {s_num['search_found']} rank-5 KR 16-2 configurations found with nu1 "
            f"orthogonal to nu2 has its p_s, where Jt is rank 1 whenever it is defined "
            f"({s_num['search_defined']} of them) and which is isolated (sigma_min grows linearly "
            "away from it). It disagrees with the paper's remark that the implication "
            "does not go both ways: the converse holds in every case measured, as it must: with "
            "p_s from eq 26, eta_i = R^T nu_i are orthogonal to y, orthogonal to each other and "
            "right-handed about y with |eta1|/|eta2| = k, so a = v2 . eta2, b = -v1 . eta2 solve "
            "eq 45 and the rows of Jt are dependent. The one case not covered is p_s straight "
            "behind the camera (y3 = -1), where Jt is undefined, and even there the factored Jt~ "
            "is rank 1. (Printed typos, see stereotrack.analysis.singularity: 1/|p - x| on the "
            "wrong block in eq 20/21; eq 44, 46, 53.)")
    elif agrees:
        verdict = ("agrees with Proposition 1 and the rank of E; the converse failed in "
                   f"{s_num['converse_counterexamples']} found cases, as the paper warns.")
    else:
        verdict = "a check failed; see the tables (E rank, sigma_min at p_s, isolation)."
    return Section(
        title="4. Singularities of the task Jacobian (Sections IV, VI, Proposition 1)",
        claim="E has rank 2 everywhere but the projection point (eq 21), so Jt = E N J loses "
              "rank only where J does. If rank J(q_s) = 5 and rank Jt(q_s, p_s) = 1, the left "
              "null vector [nu1; nu2] of J has nu1 orthogonal to nu2 and p_s = x + nu1 x nu2 / "
              "|nu1|^2 (eq 26), isolated in p; the paper adds that the converse does not hold.",
        measured=measured,
        agrees=agrees,
        verdict=verdict,
        figures=(fig,),
        numbers={**numbers, "converse_holds": converse_holds},
    )
