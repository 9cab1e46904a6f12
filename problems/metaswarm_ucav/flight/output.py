"""The files of a flight: ``flight.json``, ``trajectory.csv``, ``flight.gif`` (and ``flight.mp4``), ``plan-history.png``.

- ``flight.json``: scenario, truth, algorithm, seed, parameters, the measured quantities
  (:func:`~.measure.flight_metrics`), and every plan with its time, reason, start, waypoints,
  decision vector, predicted cost, FEs, wall time and the zones it assumed; ``attempts``: every
  plan made, flown or not, each with ``adopted`` and the ``decision`` (why);
- ``trajectory.csv``: ``t, x, y, z, plan`` of the flown track;
- ``flight.gif``: plan view over the terrain; the true zones (a pop-up from its appearance on;
  a zone turns dark while the UCAV is inside it), the flown track and the rest of the current
  plan (dashed); ``flight.mp4`` too when an MP4 encoder is found (``imageio-ffmpeg``, the extra
  ``metaswarm[video]``), else it is skipped;
- ``plan-history.png``: every plan from where it was made (light to dark in time), the flown
  track, and the true zone tracks.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle

from metaswarm.base.errors import ConfigError
from metaswarm.base.io import write_text_atomic
from metaswarm.base.plotting import save_figure

from ..output.animation import BlitGifWriter
from ..output.figures import TERRAIN_CMAP, ZONE_COLOR, terrain_grid
from .measure import flight_metrics
from .simulate import Flight


def flight_record(flight: Flight, metrics: dict | None = None) -> dict:
    """Everything about a flight as plain JSON data (``flight.json``)."""
    return {
        "scenario": flight.scenario.model_dump(mode="json"),
        "truth": flight.truth.model_dump(mode="json"),
        "algorithm": flight.algorithm,
        "seed": flight.seed,
        "params": flight.params.model_dump(mode="json"),
        "metrics": metrics if metrics is not None else flight_metrics(flight),
        "plans": [p.to_dict() for p in flight.plans],
        "attempts": [p.to_dict() for p in flight.attempts],
    }


def _extent(flight: Flight, margin: float = 3.0):
    (x0, x1), (y0, y1) = flight.scenario.terrain.x_range, flight.scenario.terrain.y_range
    return x0 - margin, x1 + margin, y0 - margin, y1 + margin


def _base(flight: Flight, figsize, rect):
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    ax = fig.add_axes(rect)
    extent = _extent(flight)
    _, _, Z = terrain_grid(flight.scenario, extent, resolution=100)
    ax.imshow(Z, extent=extent, origin="lower", cmap=TERRAIN_CMAP, alpha=0.55, interpolation="bilinear")
    for name, p in (("S", flight.scenario.start_point), ("T", flight.scenario.target_point)):
        ax.plot(p[0], p[1], "o", color="white", mec="black", ms=6, zorder=6)
        ax.annotate(name, (p[0], p[1]), xytext=(5, 5), textcoords="offset points", fontsize=9, weight="bold")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    return fig, ax


def plan_history_figure(flight: Flight) -> Figure:
    """Every plan (light to dark in time), the flown track and the true zone tracks."""
    import matplotlib

    fig, ax = _base(flight, (7.0, 7.6), (0.08, 0.12, 0.88, 0.8))
    w = flight.world
    t = flight.times
    centers = w.centers(t)
    alive = w.exists(t)
    for i in range(w.zone_count):
        c = centers[alive[:, i], i]
        if c.size == 0:
            continue
        ax.plot(c[:, 0], c[:, 1], color=ZONE_COLOR, lw=1.0, alpha=0.8)
        ax.add_patch(Circle(c[0], w.radius[i], fill=False, ec=ZONE_COLOR, ls=":", lw=1.0))
        ax.add_patch(Circle(c[-1], w.radius[i], fc=ZONE_COLOR, ec=ZONE_COLOR, alpha=0.25, lw=1.2))
        label = f"Z{i + 1}" if i < len(flight.scenario.zones) else f"pop-up {i + 1 - len(flight.scenario.zones)} (t={w.appears[i]:g})"
        ax.annotate(label, c[0], fontsize=7, color="#5a0f0f", ha="center")
    cmap = matplotlib.colormaps["viridis"]
    n = len(flight.plans)
    for k, plan in enumerate(flight.plans):
        color = cmap(0.15 + 0.75 * k / max(n - 1, 1))
        pts = plan.smoothed.points
        ax.plot(pts[:, 0], pts[:, 1], color=color, lw=1.0, ls="--", alpha=0.9)
        ax.plot(plan.start[0], plan.start[1], "o", color=color, ms=3.5)
    ax.plot(flight.points[:, 0], flight.points[:, 1], color="black", lw=2.0)
    m = flight_metrics(flight)
    ax.set_title(f"{flight.scenario.name}, {flight.truth.name}: {flight.algorithm}, {n} plan{'s' if n > 1 else ''}\n"
                 f"true time inside zones {m['time_inside']:.2f}, flown length {m['flown_length']:.1f}", fontsize=9)
    handles = [Line2D([], [], color="black", lw=2, label="flown track"),
               Line2D([], [], color=cmap(0.5), ls="--", label="plans (light → dark: later)"),
               Line2D([], [], color=ZONE_COLOR, label="true zone tracks (filled: at arrival)")]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.04), ncol=3, fontsize=8, frameon=False)
    return fig


#: Colours of the UCAVs of a team, in priority order (the first is that of a single UCAV).
UAV_COLORS = ("#1f4e99", "#e08a00", "#2a9d4b", "#8e44ad", "#c0392b", "#17becf", "#7f7f7f", "#bcbd22")


def _animate(flights, writer_for, path: Path, frames: int, dpi: int) -> Path:
    """The animation of one flight or of a team (a list of flights in the same world): the true
    zones, and per UCAV its trail, the rest of its current plan and its position."""
    flights = [flights] if isinstance(flights, Flight) else list(flights)
    first = flights[0]
    fig, ax = _base(first, (4.6, 5.0), (0.02, 0.02, 0.96, 0.9))
    ax.set_xticks([])
    ax.set_yticks([])
    for f in flights[1:]:
        for p in (f.scenario.start_point, f.scenario.target_point):
            ax.plot(p[0], p[1], "o", color="white", mec="black", ms=4, zorder=6)
    w = first.world
    patches = []
    for i in range(w.zone_count):
        patch = Circle((0, 0), w.radius[i], fc=ZONE_COLOR, ec=ZONE_COLOR, alpha=0.3, lw=1.2)
        ax.add_patch(patch)
        patches.append(patch)
    artists = []
    for k, _ in enumerate(flights):
        color = UAV_COLORS[k % len(UAV_COLORS)]
        trail, = ax.plot([], [], color=color, lw=2.2)
        plan_line, = ax.plot([], [], color="white", lw=1.0, ls="--")
        ucav, = ax.plot([], [], marker="^", ms=9, color=color, mec="black", ls="none")
        artists.append((trail, plan_line, ucav, color))
    title = ax.set_title("", fontsize=8)
    writer = writer_for([a for trio in artists for a in trio[:3]] + [title] + patches)
    duration = max(f.duration for f in flights)
    with writer.saving(fig, str(path), dpi):
        for t in np.linspace(0.0, duration, frames):
            centers, alive = w.centers(t)[0], w.exists(t)[0]
            hits = np.zeros(w.zone_count, dtype=bool)
            inside_any = False
            words = []
            for f, (trail, plan_line, ucav, color) in zip(flights, artists):
                speed = f.scenario.ucav.speed
                tf = min(t, f.duration)
                j = int(np.searchsorted(f.times, tf, side="right") - 1)
                pos = f.points[j]
                trail.set_data(f.points[: j + 1, 0], f.points[: j + 1, 1])
                plan = f.plans[int(f.plan_of[j])]
                ahead = plan.smoothed.points[plan.smoothed.distance >= speed * (tf - plan.time)]
                plan_line.set_data(ahead[:, 0], ahead[:, 1])
                ucav.set_data([pos[0]], [pos[1]])
                hit = alive & (np.hypot(*(pos[:2] - centers).T) < w.radius) if t <= f.duration else np.zeros_like(hits)
                hits |= hit
                inside = bool(hit.any())
                inside_any |= inside
                ucav.set_color(ZONE_COLOR if inside else color)
                words.append(f"plan {plan.index + 1} of {len(f.plans)}")
            for i, patch in enumerate(patches):
                patch.center = centers[i]
                patch.set_visible(bool(alive[i]))
                patch.set_alpha(0.65 if hits[i] else 0.3)
            who = first.algorithm if len(flights) == 1 else f"{len(flights)} UCAVs, {first.algorithm}"
            title.set_text(f"{who}, {first.scenario.name}: t = {t:5.1f}, " + ("; ".join(words) if len(flights) == 1
                                                                             else f"{len(flights)} tracks")
                           + ("  — inside a zone" if inside_any else ""))
            writer.grab_frame()
    return path


def mp4_writer(fps: int):
    """A matplotlib FFMpeg writer using the encoder of ``imageio-ffmpeg``, or ``None`` if it is not installed."""
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    import matplotlib
    from matplotlib.animation import FFMpegWriter

    matplotlib.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
    return lambda artists: FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])


def write_team(team, out_dir: str | Path, *, frames: int = 60, fps: int = 10, dpi: int = 60,
               video: bool = True, metrics: dict | None = None) -> list[Path]:
    """A team's files: ``flight.json`` (``uavs``: each UCAV's record, ``pairs``: the separations
    kept, ``metrics``: :func:`~.team.team_metrics`), ``trajectory.csv`` (``uav, t, x, y, z, plan``),
    ``plan-history.png`` of each UCAV (``plan-history-uavK.png``) and one ``flight.gif`` of all."""
    from .team import team_metrics

    if not 2 <= frames <= 1000:
        raise ConfigError(f"frames = {frames} is invalid: must be between 2 and 1000")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    metrics = metrics if metrics is not None else team_metrics(team)
    record = {"uavs": [flight_record(f, m) for f, m in zip(team.flights, metrics["uavs"])],
              "separation": team.separation, "pairs": team.pairs,
              "metrics": {k: v for k, v in metrics.items() if k != "uavs"}}
    written = []
    p = out / "flight.json"
    write_text_atomic(p, json.dumps(record, indent=1))
    written.append(p)
    rows = ["uav,t,x,y,z,plan"]
    for k, f in enumerate(team.flights):
        rows += [f"{k + 1},{t:.6g},{x:.6g},{y:.6g},{z:.6g},{j}" for t, (x, y, z), j in zip(f.times, f.points, f.plan_of)]
    p = out / "trajectory.csv"
    write_text_atomic(p, "\n".join(rows) + "\n")
    written.append(p)
    for k, f in enumerate(team.flights):
        written.append(save_figure(plan_history_figure(f), out / f"plan-history-uav{k + 1}.png", dpi=110))
    written.append(_animate(team.flights, lambda artists: BlitGifWriter(artists, fps=fps), out / "flight.gif", frames, dpi))
    if video:
        mp4 = mp4_writer(fps)
        if mp4 is not None:
            written.append(_animate(team.flights, mp4, out / "flight.mp4", frames, 100))
    return written


def write_flight(flight: Flight, out_dir: str | Path, *, frames: int = 60, fps: int = 10, dpi: int = 60,
                 video: bool = True) -> list[Path]:
    """Write the files of the module docstring into ``out_dir``; returns the paths written."""
    if not 2 <= frames <= 1000:
        raise ConfigError(f"frames = {frames} is invalid: must be between 2 and 1000")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    metrics = flight_metrics(flight)
    written = []
    p = out / "flight.json"
    write_text_atomic(p, json.dumps(flight_record(flight, metrics), indent=1))
    written.append(p)
    rows = ["t,x,y,z,plan"] + [f"{t:.6g},{x:.6g},{y:.6g},{z:.6g},{k}" for t, (x, y, z), k in
                                zip(flight.times, flight.points, flight.plan_of)]
    p = out / "trajectory.csv"
    write_text_atomic(p, "\n".join(rows) + "\n")
    written.append(p)
    p = out / "plan-history.png"
    written.append(save_figure(plan_history_figure(flight), p, dpi=110))
    written.append(_animate(flight, lambda artists: BlitGifWriter(artists, fps=fps), out / "flight.gif", frames, dpi))
    if video:
        mp4 = mp4_writer(fps)
        if mp4 is not None:
            written.append(_animate(flight, mp4, out / "flight.mp4", frames, 100))
    return written
