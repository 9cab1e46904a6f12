"""An animated GIF of the UCAV flying the smoothed path while the danger zones move.

Plan view over the terrain; the UCAV follows the smoothed path on the clock of the cost model
(:class:`~metaswarm_ucav.smoothing.SmoothedPath`), the zones move with their velocities, and a zone turns dark
while the UCAV is inside it. Frames are drawn on an Agg canvas (no pyplot state) by
:class:`BlitGifWriter`, a matplotlib movie writer that draws the static background once and
only the moving artists per frame, so a GIF takes a second or two.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.animation import AbstractMovieWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from metaswarm.base.io import write_bytes_atomic
from metaswarm.base.plotting import color_for, label_text

from .figures import TERRAIN_CMAP, ZONE_COLOR, flight_time, plot_extent, smoothed, terrain_grid
from ..scenario import Scenario


class BlitGifWriter(AbstractMovieWriter):
    """A matplotlib movie writer for GIFs that redraws only ``artists`` (made animated) on top
    of a background drawn once, and maps every frame to one palette drawn from frames across
    the animation."""

    def __init__(self, artists, fps: int = 9, colors: int = 255, key_colors=()):
        super().__init__(fps=fps)
        self.artists = list(artists)
        self.colors = colors
        #: colours that must be exact in the palette although they cover few pixels (markers, lines)
        self.key_colors = tuple(key_colors)
        for artist in self.artists:
            artist.set_animated(True)

    def setup(self, fig, outfile, dpi=None):
        super().setup(fig, outfile, dpi)
        fig.set_dpi(self.dpi)
        self._frames, self._background = [], None

    def grab_frame(self, **savefig_kwargs):
        from PIL import Image

        canvas = self.fig.canvas
        if self._background is None:
            canvas.draw()
            self._background = canvas.copy_from_bbox(self.fig.bbox)
        else:
            canvas.restore_region(self._background)
        for artist in self.artists:
            self.fig.draw_artist(artist)
        self._frames.append(Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy()))

    def finish(self):
        from PIL import Image

        # one palette for every frame (no flicker), made from frames across the whole flight so
        # that colours which appear late (the UCAV inside a zone) are in it
        sample = self._frames[:: max(1, len(self._frames) // 6)]
        w, h = sample[0].size
        block = h // 8
        strip = Image.new("RGB", (w // 2, (h // 2) * len(sample) + block * len(self.key_colors)))
        for k, frame in enumerate(sample):
            strip.paste(frame.reduce(2), (0, (h // 2) * k))
        from matplotlib.colors import to_rgb

        for k, color in enumerate(self.key_colors):
            rgb = tuple(int(round(255 * c)) for c in to_rgb(color))
            strip.paste(rgb, (0, (h // 2) * len(sample) + block * k, w // 2, (h // 2) * len(sample) + block * (k + 1)))
        palette = strip.quantize(colors=self.colors)
        frames = [frame.quantize(palette=palette, dither=Image.Dither.NONE) for frame in self._frames]
        import io

        buffer = io.BytesIO()  # written whole and atomically: never a truncated GIF
        frames[0].save(buffer, format="GIF", save_all=True, append_images=frames[1:], duration=int(1000 / self.fps), loop=0)
        write_bytes_atomic(self.outfile, buffer.getvalue())


def write_flight_gif(scenario: Scenario, waypoints, path: str | Path, *, frames: int = 30, dpi: int = 125,
                     fps: int = 8, label: str = "") -> Path:
    """Write the animation of one path to ``path`` (a ``.gif``) and return ``path``.

    At the default ``dpi`` the frames are 825 px wide, large enough to read the title and
    tell the zones apart."""
    if not 2 <= frames <= 400:
        raise ValueError(f"frames must be between 2 and 400, got {frames}")
    W = np.asarray(waypoints, dtype=float)
    sm = smoothed(scenario, W)
    t_end = flight_time(scenario, W)
    extent = plot_extent(scenario, {"path": W}, t_end)

    fig = Figure(figsize=(6.6, 7.0))
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.9))
    X, Y, Z = terrain_grid(scenario, extent, resolution=100)
    ax.imshow(Z, extent=extent, origin="lower", cmap=TERRAIN_CMAP, alpha=0.55, interpolation="bilinear")
    ax.plot(sm.points[:, 0], sm.points[:, 1], color="white", lw=1.0, ls="--", alpha=0.9)
    for name, p in (("S", scenario.start_point), ("T", scenario.target_point)):
        ax.plot(p[0], p[1], "o", color="white", mec="black", ms=6)
        ax.annotate(name, (p[0], p[1]), xytext=(5, 5), textcoords="offset points", fontsize=9, weight="bold")
    zones = []
    for zone in scenario.zones:
        patch = Circle(zone.center, zone.radius, fc=ZONE_COLOR, ec=ZONE_COLOR, alpha=0.3, lw=1.2)
        ax.add_patch(patch)
        zones.append((zone, patch))
    color = color_for(0)
    trail, = ax.plot([], [], color=color, lw=2.2)
    ucav, = ax.plot([], [], marker="^", ms=9, color=color, mec="black", ls="none")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    title = ax.set_title("", fontsize=11)

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    moving = [trail, ucav, title] + [patch for _, patch in zones]
    writer = BlitGifWriter(moving, fps=fps, key_colors=(color, ZONE_COLOR, "black", "white"))
    with writer.saving(fig, str(path), dpi):
        for t in np.linspace(0.0, t_end, frames):
            pos = sm.position_at(t)
            done = sm.time <= t
            trail.set_data(np.append(sm.points[done, 0], pos[0]), np.append(sm.points[done, 1], pos[1]))
            ucav.set_data([pos[0]], [pos[1]])
            inside = False
            for zone, patch in zones:
                c = zone.center_at(t)
                patch.center = c
                hit = np.hypot(pos[0] - c[0], pos[1] - c[1]) < zone.radius
                patch.set_alpha(0.65 if hit else 0.3)
                inside |= bool(hit)
            ucav.set_color(ZONE_COLOR if inside else color)
            title.set_text(f"{label_text(label) + ': ' if label else ''}{label_text(scenario.name)}, t = {t:5.1f} / {t_end:.1f}"
                           + ("  — inside a zone" if inside else ""))
            writer.grab_frame()
    return path
