"""The figures of the fronts (:mod:`motplan.plots`): parallel coordinates and the
scatter matrix (Figs. 11-12), the picks and refinements (Fig. 13), the convergence and
the front polishing. Each ``draw_*`` returns its figure; :mod:`motplan.plots` saves it."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from symbolic.model import MAXIMIZE, OBJECTIVE_UNITS, OBJECTIVES  # noqa: E402

from .plots_style import ALG_NAMES, _unit  # noqa: E402


def _objective_labels(const=None, scales=None) -> list:
    labs = []
    for k, (n, u) in enumerate(zip(OBJECTIVES, OBJECTIVE_UNITS)):
        lab = f"{n}\n[{_unit(u)}]" + (" (max)" if MAXIMIZE[k] else "")
        note = scales[k].note if scales is not None else ""
        if const is not None and const[k] and not note:
            note = "(constant)"
        labs.append(lab + (f"\n{note}" if note else ""))
    return labs


# ---------------------------------------------------------------------- Figs. 11-12
def draw_front_parallel(run) -> Figure:
    fig, ax = plt.subplots(figsize=(12, 6.5))
    scales = run.scales()
    x = np.arange(len(OBJECTIVES))
    handles = []
    for alg, F in run.fronts().items():
        if not len(F):
            continue
        c = run.colour[alg]
        alpha = float(np.clip(8.0 / len(F), 0.08, 0.6))
        for row in run.normalise(F):
            ax.plot(x, row, color=c, alpha=alpha, lw=1)
        feas = "" if run.record.algorithms[alg].feasible else ", infeasible"
        count = f"{len(F)} point" + ("s" if len(F) != 1 else "")
        handles.append(Line2D([], [], color=c, lw=1.5,
                              label=f"{ALG_NAMES.get(alg, alg)} front ({count}{feas})"))
    for s in run.solutions:
        if s.f is None:
            continue
        mk = "o" if s.which == "pick" else "s"
        ax.plot(x, run.normalise(s.f), s.style, color=s.colour, lw=3, marker=mk, ms=8,
                markeredgecolor="k", zorder=4)
        handles.append(Line2D([], [], color=s.colour, ls=s.style, lw=3, marker=mk,
                              markeredgecolor="k", label=s.label))
    for i, sc in zip(x, scales):
        ax.axvline(i, color="k", lw=0.8)
        ax.text(i, -0.05, f"{sc.bottom:.4g}", ha="center", va="top", fontsize=8)
        top = f"{sc.top:.4g}" + (f" (max {sc.hi:.3g})" if sc.kind == "clip" else "")
        ax.text(i, 1.05, top, ha="center", va="bottom", fontsize=8)
        for d in sc.decades():  # tick marks at the powers of ten of a log axis
            y = float(sc(d))
            ax.plot([i - 0.04, i + 0.04], [y, y], color="k", lw=0.8)
            ax.text(i + 0.06, y, f"{d:.0e}", va="center", fontsize=7)
    ax.set_xticks(x, _objective_labels(scales=scales))
    ax.set_xlim(-0.3, len(x) - 0.7)
    ax.set_ylim(-0.15, 1.15)
    ax.set_ylabel("objective, normalised per axis (its ends: the values printed)")
    ax.set_title("Pareto fronts in parallel coordinates (axis ends: the values drawn there; "
                 "an axis with outliers is log-scaled or clipped, as its label says)",
                 fontsize=10)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=3, fontsize=9)
    fig.tight_layout()
    return fig


def _padded(lo, hi):
    if hi - lo <= 1e-12 * max(1.0, abs(hi)):
        d = 0.5 * abs(hi) if hi != 0 else 1.0
        return lo - d, hi + d
    d = 0.06 * (hi - lo)
    return lo - d, hi + d


def draw_front_scatter(run) -> Figure:
    n = len(OBJECTIVES)
    fig = plt.figure(figsize=(15, 15))
    lo, hi, const = run.union_range()
    labels = [f"{o} [{_unit(u)}]" for o, u in zip(OBJECTIVES, OBJECTIVE_UNITS)]
    fronts = run.fronts()
    P = run.polished()[0]
    for i in range(n):
        for j in range(n):
            if j > i:
                continue
            ax = fig.add_subplot(n, n, i * n + j + 1)
            for alg, F in fronts.items():
                if not len(F):
                    continue
                c = run.colour[alg]
                if i == j:
                    ax.hist(F[:, i], bins=min(12, max(1, len(F))), range=_padded(lo[i], hi[i]),
                            histtype="step", color=c, lw=1.5)
                else:
                    ax.scatter(F[:, j], F[:, i], s=10, color=c, alpha=0.6)
            if i != j:
                if len(P):
                    ax.scatter(P[:, j], P[:, i], s=40, marker="^", facecolor="none",
                               edgecolor="k", lw=1.1, zorder=3)
                for s in run.solutions:
                    if s.f is not None:
                        f = s.f
                        ax.scatter(f[j], f[i], s=110, color=s.colour, edgecolor="k", zorder=4,
                                   marker="*" if s.which == "pick" else "D")
                ax.set_ylim(*_padded(lo[i], hi[i]))
            ax.set_xlim(*_padded(lo[j], hi[j]))
            ax.xaxis.set_major_locator(MaxNLocator(4))
            ax.yaxis.set_major_locator(MaxNLocator(5))
            ax.tick_params(labelsize=7)
            if i == n - 1:
                ax.set_xlabel(labels[j], fontsize=9)
            if j == 0:
                ax.set_ylabel(labels[i] if i else f"count ({labels[0]})", fontsize=9)
    handles = [Line2D([], [], ls="", marker="o", color=run.colour[a], label=f"{ALG_NAMES.get(a, a)} front")
               for a in run.algs if len(fronts[a])]
    handles += [Line2D([], [], ls="", marker="*" if s.which == "pick" else "D", ms=11, color=s.colour,
                       markeredgecolor="k", label=s.label) for s in run.solutions]
    if len(P):
        handles.append(Line2D([], [], ls="", marker="^", ms=8, markerfacecolor="none",
                              markeredgecolor="k", label="polished front members (IPOPT)"))
    fig.legend(handles=handles, loc="upper right", fontsize=11, bbox_to_anchor=(0.95, 0.95))
    fig.suptitle("Pareto fronts: pairwise scatter (diagonal: histograms)", fontsize=14)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.06, top=0.95, wspace=0.35, hspace=0.3)
    return fig


# ---------------------------------------------------------------------- Fig. 13
def draw_picks(run) -> Figure:
    fig, ax = plt.subplots(figsize=(13, 6.5))
    lo, hi, const = run.union_range()
    sols = [s for s in run.solutions if s.f is not None]
    x = np.arange(len(OBJECTIVES))
    width = 0.8 / max(1, len(sols))
    for k, s in enumerate(sols):
        h = run.normalise(s.f)
        pos = x - 0.4 + width * (k + 0.5)
        lab = s.label + f" ($\\mu_{{avg}}$ = {s.sol.mu_avg:.3f})"
        ax.bar(pos, h, width * 0.92, color=s.colour, alpha=0.85 if s.which == "pick" else 0.5,
               edgecolor="k", linewidth=1.2, hatch=None if s.which == "pick" else "//", label=lab)
        for xp, hv, v in zip(pos, h, s.f):
            ax.annotate(f"{v:.4g}", (xp, hv), xytext=(0, 3), textcoords="offset points",
                        rotation=90, ha="center", va="bottom", fontsize=8)
    ax.set_xticks(x, _objective_labels(const, run.scales()))
    ax.set_ylim(0, 1.45)
    ax.set_ylabel("objective, normalised over fronts and picks (axis scales as labelled)")
    ax.set_title("Best-compromise solutions (fuzzy average membership, eq. 29) and refinements; "
                 "labels: actual values")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(loc="upper right", fontsize=9)
    fig.tight_layout()
    return fig


def draw_convergence(run) -> Figure:
    fig, ax = plt.subplots(figsize=(9, 5.5))
    drawn = False
    for alg in run.algs:
        ne, hv = run.record.algorithms[alg].convergence_curve
        n = len(ne)
        if n:
            ax.plot(ne, hv, "-o", ms=3, color=run.colour[alg], label=ALG_NAMES.get(alg, alg))
            drawn = True
    if not drawn:
        ax.text(0.5, 0.5, "no convergence history in this run", ha="center", va="center",
                transform=ax.transAxes)
    else:
        ax.legend()
    ax.set_xlabel("function evaluations")
    ax.set_ylabel("hypervolume of the front [-]")
    ax.set_title("Convergence: hypervolume against evaluations")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


POLISH_PAIRS = ((0, 1), (0, 3), (1, 5))  # (x, y) objectives of the polishing figure's panels


def draw_polish(run) -> Figure:
    """The front polishing: the evolutionary front (all algorithms, grey), each accepted
    refinement as an arrow from its start member, and both hypervolumes."""
    pol = run.record.polish
    P, P0, kinds = run.polished()
    fig, axes = plt.subplots(1, len(POLISH_PAIRS), figsize=(16, 5.5))
    fronts = [F for F in run.fronts().values() if len(F)]
    lo, hi, _ = run.union_range()
    labels = [f"{o} [{_unit(u)}]" for o, u in zip(OBJECTIVES, OBJECTIVE_UNITS)]
    for ax, (j, i) in zip(axes, POLISH_PAIRS):
        for F in fronts:
            ax.scatter(F[:, j], F[:, i], s=8, color="0.65", alpha=0.6)
        for f, f0, kind in zip(P, P0, kinds):
            c = {"min_time": "tab:red", "end": "tab:purple"}.get(kind, "tab:green")
            ax.annotate("", (f[j], f[i]), (f0[j], f0[i]),
                        arrowprops={"arrowstyle": "->", "color": c, "lw": 1.4})
            ax.scatter(f[j], f[i], s=45, marker="^", color=c, edgecolor="k", zorder=3)
        ax.set_xlim(*_padded(lo[j], hi[j]))
        ax.set_ylim(*_padded(lo[i], hi[i]))
        ax.set_xlabel(labels[j])
        ax.set_ylabel(labels[i])
        ax.grid(alpha=0.3)
    handles = [Line2D([], [], ls="", marker="o", color="0.65", label="evolutionary front"),
               Line2D([], [], ls="", marker="^", color="tab:green", markeredgecolor="k",
                      label="member polished in place"),
               Line2D([], [], ls="", marker="^", color="tab:red", markeredgecolor="k",
                      label="minimum-time refinement"),
               Line2D([], [], ls="", marker="^", color="tab:purple", markeredgecolor="k",
                      label="end refinement (one objective)")]
    axes[0].legend(handles=handles, fontsize=9)
    if pol is not None:
        title = (f"Front polishing: hypervolume {pol.evolutionary.hypervolume:.4f} "
                 f"(evolutionary) -> {pol.front.hypervolume:.4f} (polished); shortest "
                 f"duration {pol.evolutionary.min_duration:.3f} s -> "
                 f"{pol.front.min_duration:.3f} s")
    else:
        title = "Front polishing: no polishing record in this run"
    fig.suptitle(title)
    fig.tight_layout()
    return fig
