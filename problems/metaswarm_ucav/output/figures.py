"""Figures of a scenario and of planned paths (the paper's Figs. 1, 6, 8/11/14 and 9/12/15).

Every function returns a :class:`matplotlib.figure.Figure` (no pyplot state, no GUI backend);
save it with ``fig.savefig(path)``. Paths are given as ``{label: waypoints (p, 3)}``; the
smoothed path (Section 5) is what is drawn, the waypoints are marked on it.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch

from metaswarm.base.plotting import MAX_TITLE, color_for, label_text

from ..scenario import Scenario
from ..smoothing import SmoothedPath, smooth_path

ZONE_COLOR = "#c0392b"
TRACK_COLOR = "black"
TERRAIN_CMAP = "gist_earth"


def smoothed(scenario: Scenario, waypoints, spacing: float = 0.25) -> SmoothedPath:
    return smooth_path(np.asarray(waypoints, dtype=float), min_turn_radius=scenario.ucav.min_turn_radius,
                       speed=scenario.ucav.speed, spacing=spacing)


def flight_time(scenario: Scenario, waypoints) -> float:
    """Time the UCAV needs for the polyline (U4)."""
    W = np.asarray(waypoints, dtype=float)
    return float(np.linalg.norm(np.diff(W, axis=0), axis=1).sum()) / scenario.ucav.speed


def nearest_times(scenario: Scenario, waypoints, samples: int = 4000) -> np.ndarray:
    """For each zone, the time at which the UCAV (on the polyline) is horizontally nearest its center."""
    W = np.asarray(waypoints, dtype=float)
    seg = np.linalg.norm(np.diff(W, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.linspace(0.0, cum[-1], samples)
    xy = np.stack([np.interp(s, cum, W[:, c]) for c in (0, 1)], axis=1)
    t = s / scenario.ucav.speed
    out = np.empty(len(scenario.zones))
    for i, zone in enumerate(scenario.zones):
        d = np.linalg.norm(xy - zone.center_at(t), axis=1)
        out[i] = t[int(np.argmin(d))]
    return out


def plot_extent(scenario: Scenario, paths: Mapping[str, np.ndarray], t_end: float, margin: float = 3.0):
    """``(x0, x1, y0, y1)``: the map rectangle grown to hold the paths and the zone tracks."""
    (x0, x1), (y0, y1) = scenario.terrain.x_range, scenario.terrain.y_range
    pts = [np.asarray(W, dtype=float)[:, :2] for W in paths.values()]
    for z in scenario.zones:
        track = z.center_at(np.array([0.0, t_end]))
        pts += [track - z.radius, track + z.radius]
    if pts:
        allp = np.concatenate(pts)
        x0, x1 = min(x0, allp[:, 0].min() - margin), max(x1, allp[:, 0].max() + margin)
        y0, y1 = min(y0, allp[:, 1].min() - margin), max(y1, allp[:, 1].max() + margin)
    return x0, x1, y0, y1


def terrain_grid(scenario: Scenario, extent, resolution: int = 160):
    x0, x1, y0, y1 = extent
    gx = np.linspace(x0, x1, resolution)
    gy = np.linspace(y0, y1, max(2, int(resolution * (y1 - y0) / max(x1 - x0, 1e-9))))
    X, Y = np.meshgrid(gx, gy)
    return X, Y, scenario.terrain_model.height(X, Y)


def _draw_terrain_contours(fig, ax, scenario, extent):
    X, Y, Z = terrain_grid(scenario, extent)
    filled = ax.contourf(X, Y, Z, levels=14, cmap=TERRAIN_CMAP, alpha=0.55)
    ax.contour(X, Y, Z, levels=14, colors="k", linewidths=0.3, alpha=0.35)
    fig.colorbar(filled, ax=ax, shrink=0.8, pad=0.02, label="terrain altitude z(x, y)")


def _label_endpoints(ax, scenario):
    for name, p, dy in (("S", scenario.start_point, -1), ("T", scenario.target_point, 1)):
        ax.plot(p[0], p[1], marker="o" if name == "S" else "*", ms=11 if name == "T" else 8,
                color="white", mec="black", mew=1.5, zorder=6)
        ax.annotate(f"{name} ({p[0]:g}, {p[1]:g})", (p[0], p[1]), xytext=(8, 8 * dy), textcoords="offset points",
                    fontsize=9, weight="bold", zorder=7,
                    bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.8))


def plan_figure(scenario: Scenario, paths: Mapping[str, np.ndarray], costs: Mapping[str, str] | None = None,
                title: str | None = None, nearest_for: str | None = None) -> Figure:
    """2D plan (Figs. 8, 11, 14): terrain contours; each zone at its start position (solid),
    its track (black line, arrow at the end of the flight), and its position when the UCAV of
    one path, ``nearest_for`` (default: the first), is nearest to it (dashed, in that path's
    color: circles for several paths at once could not be told apart); the smoothed paths; S and T.

    ``costs`` maps a label to a short text shown after it (e.g. the cost).
    """
    paths = {k: np.asarray(v, dtype=float) for k, v in paths.items()}
    t_end = max((flight_time(scenario, W) for W in paths.values()), default=scenario.max_length / scenario.ucav.speed)
    extent = plot_extent(scenario, paths, t_end)
    texts = {label: textwrap.fill(label_text(label) + (f" — {costs[label]}" if costs and label in costs else ""), 60)
             for label in paths}
    if len(paths) >= 3:  # one column: a row per text line and three for the zone symbols
        legend_rows = sum(t.count("\n") + 1 for t in texts.values()) + 3
    else:
        legend_rows = max(2, max((t.count("\n") + 1 for t in texts.values()), default=1) + 1)
    fig = Figure(figsize=(7.6, 7.0 + 0.2 * legend_rows), layout="constrained")
    ax = fig.add_subplot()
    _draw_terrain_contours(fig, ax, scenario, extent)

    for i, zone in enumerate(scenario.zones, start=1):
        c0 = np.asarray(zone.center)
        ax.add_patch(Circle(c0, zone.radius, fc=ZONE_COLOR, ec=ZONE_COLOR, alpha=0.28, lw=1.5, zorder=3))
        ax.add_patch(Circle(c0, zone.radius, fill=False, ec=ZONE_COLOR, lw=1.5, zorder=3))
        moving = any(zone.velocity)
        if moving:
            c1 = zone.center_at(t_end)
            ax.annotate("", xy=c1, xytext=c0, zorder=4,
                        arrowprops=dict(arrowstyle="-|>", color=TRACK_COLOR, lw=1.6, shrinkA=0, shrinkB=0))
        ax.text(c0[0], c0[1] + 0.5 * zone.radius, f"Z{i}" + ("" if moving else " (fixed)"), ha="center", va="center", fontsize=9,
                weight="bold", color="#5a0f0f", zorder=5)

    if nearest_for is None:
        nearest_for = next(iter(paths), None)
    for j, (label, W) in enumerate(paths.items()):
        color = color_for(j)
        sm = smoothed(scenario, W)
        ax.plot(sm.points[:, 0], sm.points[:, 1], color=color, lw=2.2, zorder=5, label=texts[label])
        ax.plot(W[1:-1, 0], W[1:-1, 1], "o", color=color, ms=3.5, mec="white", mew=0.6, zorder=5)
        if len(paths) > 1:                       # name each path on the plot, not only in the legend
            at = sm.points[int((0.3 + 0.4 * j / max(len(paths) - 1, 1)) * (len(sm.points) - 1))]
            ax.annotate(label, at[:2], xytext=(6, -4), textcoords="offset points", fontsize=8, color=color,
                        weight="bold", zorder=7, bbox=dict(boxstyle="round,pad=0.15", fc="white", ec=color, alpha=0.85))
        if label != nearest_for:
            continue
        nearest_color = color
        for i, (zone, t) in enumerate(zip(scenario.zones, nearest_times(scenario, W)), start=1):
            if not any(zone.velocity):
                continue
            c = zone.center_at(t)
            ax.add_patch(Circle(c, zone.radius, fill=False, ec=color, ls="--", lw=1.1, zorder=4))
            u = sm.position_at(t)
            ax.plot([u[0], c[0]], [u[1], c[1]], color=color, lw=0.6, ls=":", zorder=4)
    _label_endpoints(ax, scenario)

    handles, _ = ax.get_legend_handles_labels()
    handles += [Patch(fc=ZONE_COLOR, ec=ZONE_COLOR, alpha=0.4, label="danger zone at t = 0"),
                Line2D([], [], color=TRACK_COLOR, lw=1.6, label="zone track until the UCAV reaches T")]
    if any(any(z.velocity) for z in scenario.zones) and nearest_for in paths:
        who = "the UCAV" if len(paths) == 1 else f"the {nearest_for} UCAV"
        handles.append(Line2D([], [], color=nearest_color, ls="--", lw=1.1, label=f"zone when {who} is nearest"))
    fig.legend(handles=handles, loc="outside lower center", ncol=2 if len(paths) < 3 else 1, fontsize=8,
               frameon=False)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(textwrap.fill(label_text(title or f"{scenario.name}: {scenario.description}", MAX_TITLE), 80), fontsize=10)
    return fig


def _cylinder(ax, center, radius, z0, z1, color):
    th = np.linspace(0, 2 * np.pi, 40)
    zz = np.array([z0, z1])
    TH, ZZ = np.meshgrid(th, zz)
    ax.plot_surface(center[0] + radius * np.cos(TH), center[1] + radius * np.sin(TH), ZZ,
                    color=color, alpha=0.22, linewidth=0, shade=False, zorder=2)
    for z in (z0, z1):
        ax.plot(center[0] + radius * np.cos(th), center[1] + radius * np.sin(th), np.full_like(th, z),
                color=color, lw=0.8, alpha=0.8, zorder=2)


def view3d_figure(scenario: Scenario, paths: Mapping[str, np.ndarray], costs: Mapping[str, str] | None = None,
                  title: str | None = None) -> Figure:
    """3D view (Figs. 9, 12, 15): terrain surface, the zones as cylinders at their start
    positions with their tracks on top, the smoothed paths, S and T."""
    paths = {k: np.asarray(v, dtype=float) for k, v in paths.items()}
    t_end = max((flight_time(scenario, W) for W in paths.values()), default=scenario.max_length / scenario.ucav.speed)
    extent = plot_extent(scenario, paths, t_end)
    z_min, z_max = scenario.z_limits
    top = z_max + 0.15 * (z_max - z_min)
    fig = Figure(figsize=(8.4, 7.4), layout="constrained")
    # drawn in the order of zorder, not by depth: terrain, then zones, then the paths on top,
    # so that no hill hides a path (the paths fly above the terrain anyway)
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    X, Y, Z = terrain_grid(scenario, extent, resolution=70)
    ax.plot_surface(X, Y, Z, cmap=TERRAIN_CMAP, alpha=0.5, linewidth=0, antialiased=True, rcount=70, ccount=70,
                    zorder=1)
    for i, zone in enumerate(scenario.zones, start=1):
        _cylinder(ax, zone.center, zone.radius, z_min, top, ZONE_COLOR)
        if any(zone.velocity):
            c = zone.center_at(np.array([0.0, t_end]))
            ax.plot(c[:, 0], c[:, 1], [top, top], color=TRACK_COLOR, lw=1.8, zorder=3)
        ax.text(zone.center[0], zone.center[1], top + 0.4, f"Z{i}", color="#5a0f0f", fontsize=8, weight="bold",
                zorder=3)
    for j, (label, W) in enumerate(paths.items()):
        sm = smoothed(scenario, W)
        text = label_text(label) + (f" — {costs[label]}" if costs and label in costs else "")
        ax.plot(sm.points[:, 0], sm.points[:, 1], sm.points[:, 2], color="white", lw=4.2, alpha=0.8, zorder=5)
        ax.plot(sm.points[:, 0], sm.points[:, 1], sm.points[:, 2], color=color_for(j), lw=2.4, zorder=6,
                label=textwrap.fill(text, 60))
    for name, p in (("S", scenario.start_point), ("T", scenario.target_point)):
        ax.scatter([p[0]], [p[1]], [p[2]], color="white", edgecolor="black", s=50, depthshade=False, zorder=7)
        ax.text(p[0], p[1], p[2] + 0.6, name, fontsize=10, weight="bold", zorder=7)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_zlim(z_min, top + 1)
    ax.set_box_aspect((extent[1] - extent[0], extent[3] - extent[2], 0.35 * max(extent[1] - extent[0], 1)))
    ax.view_init(elev=38, azim=-120)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("altitude")
    handles, _ = ax.get_legend_handles_labels()
    handles += [Patch(fc=ZONE_COLOR, alpha=0.4, label="danger zone at t = 0 (cylinder)"),
                Line2D([], [], color=TRACK_COLOR, lw=1.8, label="zone track")]
    fig.legend(handles=handles, loc="outside lower center", ncol=2 if len(paths) < 3 else 1, fontsize=8,
               frameon=False)
    ax.set_title(textwrap.fill(label_text(title or f"{scenario.name}: {scenario.description}", MAX_TITLE - 5) + " (3D)", 80), fontsize=10)
    return fig


def sharpest_connection(smoothed_path: SmoothedPath) -> int:
    """Index (into ``fillets``) of the connection with the largest turn that has an arc."""
    best, best_turn = 0, -1.0
    for k, f in enumerate(smoothed_path.fillets):
        if f.center is not None and math.pi - f.beta > best_turn:
            best, best_turn = k, math.pi - f.beta
    return best


def smoothing_figure(scenario: Scenario, waypoints, connection: int | None = None, title: str | None = None) -> Figure:
    """Smoothing (Fig. 6 and Fig. 5): left, the whole path in plan with the polyline and the
    smoothed path, arcs highlighted; right, one connection in the plane of its two segments with
    the fillet of Eq. (32), its center of Eq. (33) and the tangent points.

    ``connection`` is the waypoint index ``i`` of ``w_i`` (1-based); default: the sharpest turn.
    """
    W = np.asarray(waypoints, dtype=float)
    sm = smoothed(scenario, W, spacing=0.1)
    fig = Figure(figsize=(11.0, 5.4), layout="constrained")
    left, right = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)

    left.plot(W[:, 0], W[:, 1], color="grey", lw=1.0, ls="--", marker="o", ms=3.5, label="polyline (waypoints)")
    left.plot(sm.points[:, 0], sm.points[:, 1], color=color_for(0), lw=1.6, label="smoothed path")
    for f in sm.fillets:
        if f.center is not None:
            arc = _arc_points(f)
            left.plot(arc[:, 0], arc[:, 1], color="#f1a208", lw=3.2, solid_capstyle="round")
    left.plot([], [], color="#f1a208", lw=3.2, label="fillet arcs, Eq. (32)")
    _label_endpoints(left, scenario)
    left.set_aspect("equal")
    left.set_xlabel("x")
    left.set_ylabel("y")
    left.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize=8, frameon=False)
    left.set_title("the path before and after smoothing (plan view)", fontsize=10)

    if not sm.fillets:
        right.text(0.5, 0.5, "no interior waypoint", ha="center", va="center", transform=right.transAxes)
        right.set_axis_off()
        return fig
    k = sharpest_connection(sm) if connection is None else int(connection) - 1
    if not 0 <= k < len(sm.fillets):
        raise ValueError(f"connection must be between 1 and {len(sm.fillets)}, got {connection}")
    f = sm.fillets[k]
    w_prev, w, w_next = W[f.index - 1], W[f.index], W[f.index + 1]
    e1 = (w - w_prev) / np.linalg.norm(w - w_prev)          # along the incoming segment
    out = w_next - w
    e2 = out - (out @ e1) * e1
    e2 = e2 / np.linalg.norm(e2) if np.linalg.norm(e2) > 1e-12 else np.array([-e1[1], e1[0], 0.0])

    def local(P):
        P = np.atleast_2d(P) - w
        return np.stack([P @ e1, P @ e2], axis=1)

    poly = local(np.array([w_prev, w, w_next]))
    right.plot(poly[:, 0], poly[:, 1], color="grey", ls="--", lw=1.2, marker="o", ms=5, label="segments")
    for name, P, off in ((f"w{f.index - 1}", w_prev, (-6, 8)), (f"w{f.index}", w, (6, 6)), (f"w{f.index + 1}", w_next, (6, -12))):
        q = local(P)[0]
        right.annotate(name, q, xytext=off, textcoords="offset points", fontsize=9)
    if f.center is not None:
        C, A, B = local(f.center)[0], local(f.entry)[0], local(f.exit)[0]
        arc = local(_arc_points(f))
        right.plot(arc[:, 0], arc[:, 1], color="#f1a208", lw=3.2, label="fillet arc A→B")
        circle = Circle(C, f.radius, fill=False, ec="#f1a208", ls=":", lw=1.0)
        right.add_patch(circle)
        right.plot(*C, "k+", ms=10)
        right.plot([C[0], A[0]], [C[1], A[1]], color="k", lw=0.8)
        right.plot([C[0], B[0]], [C[1], B[1]], color="k", lw=0.8)
        right.plot([C[0], 0.0], [C[1], 0.0], color="k", lw=0.6, ls=":", label="bisector")
        for name, P in (("A", A), ("B", B), ("C", C)):
            right.annotate(name, P, xytext=(5, 5), textcoords="offset points", fontsize=10, weight="bold")
        mid = 0.5 * (C + A)
        right.annotate(f"R = {f.radius:.3g}", mid, xytext=(4, -12), textcoords="offset points", fontsize=9)
    verdict = "possible" if f.possible else "impossible"
    radius = "∞" if not math.isfinite(f.radius) else f"{f.radius:.3g}"
    right.set_title(textwrap.fill(f"connection at w{f.index}: β = {math.degrees(f.beta):.1f}°, R = {radius}, "
                                  f"min turn radius {scenario.ucav.min_turn_radius:g} → {verdict}", 60), fontsize=10)
    right.set_aspect("equal")
    right.set_xlabel("along the incoming segment")
    right.set_ylabel("across, in the plane of the two segments")
    right.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=4, fontsize=8, frameon=False)
    if title:
        fig.suptitle(label_text(title, MAX_TITLE))
    return fig


def _arc_points(f, n: int = 60) -> np.ndarray:
    u0, u1 = f.entry - f.center, f.exit - f.center
    phi = math.pi - f.beta
    u = np.linspace(0, 1, n)
    return f.center + (np.sin((1 - u) * phi)[:, None] * u0 + np.sin(u * phi)[:, None] * u1) / math.sin(phi)


def terrain_figure(scenario: Scenario, title: str | None = None) -> Figure:
    """The terrain of Eq. (1) alone over the map rectangle (Fig. 1)."""
    (x0, x1), (y0, y1) = scenario.terrain.x_range, scenario.terrain.y_range
    X, Y, Z = terrain_grid(scenario, (x0, x1, y0, y1), resolution=90)
    fig = Figure(figsize=(8.0, 6.4), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    surf = ax.plot_surface(X, Y, Z, cmap=TERRAIN_CMAP, linewidth=0, antialiased=True, rcount=90, ccount=90)
    z_min, z_max = scenario.z_limits
    ax.contour(X, Y, Z, levels=12, zdir="z", offset=z_min, cmap=TERRAIN_CMAP, linewidths=0.8)
    ax.set_zlim(z_min, z_max)
    ax.set_box_aspect((x1 - x0, y1 - y0, 0.35 * (x1 - x0)))
    ax.view_init(elev=35, azim=-125)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    fig.colorbar(surf, ax=ax, shrink=0.6, pad=0.08, label="terrain altitude")
    t = scenario.terrain
    ax.set_title(title or f"terrain z = sin(x/5+1) + sin(y/5) + cos({t.a:g}r) + sin({t.b:g}r)", fontsize=10)
    return fig
