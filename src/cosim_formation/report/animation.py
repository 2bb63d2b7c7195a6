"""An animation of a flight: the formation from above and in 3-D, the links by state.

Each frame shows where the vehicles really are (plant positions), every link of the
scenario as a line coloured by its state at that time, each follower coloured by the age
of the leader data it holds (its value written beside it in formations of up to
:data:`~cosim_formation.report.style.MANY` vehicles), and the time.

Link states:

- **down**: the time lies in one of the link's down windows (red, dashed);
- **relayed**: the link is up, its sender is a follower, and its receiver holds leader
  data newer than the last sample its own link from the leader brought before that link
  went down -- so the data came through a relay; every such link into the receiver is
  drawn so (green, thick). This is read from the record and the schedule, not from the
  channel's packets;
- **up**: otherwise (grey).

The file is a GIF written by Pillow, and also an MP4 when ffmpeg is installed. Cost: the
still parts (axes, ticks, the 3-D panes, the colour bar, the legend) are drawn once; each
frame restores that background and draws only what moves (the links, the vehicles, the
labels, the clock), once for every file (100 frames by default). :func:`animate` returns
what it wrote with the seconds it took, which ``run --animate`` prints
(``bench/bench_animation.py`` measures Table 1).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import animation
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.lines import Line2D
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from cosim_formation.report import style
from cosim_formation.report.figures import TRUE
from cosim_formation.report.record import FlightRecord

#: file names written
GIF, MP4 = "animation.gif", "animation.mp4"
#: resolution of the frames, dots per inch (960 x 480 pixels)
DPI = 80
#: link state -> colour, line style, width
LINK_STYLE = {"up": ("#9e9e9e", "-", 0.8), "down": ("#d62728", "--", 1.2),
              "relayed": ("#2ca02c", "-", 2.2)}


@dataclass(frozen=True)
class LinkSchedule:
    """A directed link and its down windows.

    Attributes
    ----------
    sender, receiver : str
        Vehicle names.
    down : tuple of (float, float)
        Windows [start, end) in s.

    """

    sender: str
    receiver: str
    down: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class Written:
    """What :func:`animate` wrote: files, frames, seconds it took."""

    files: list[Path]
    frames: int
    seconds: float


def schedules(scenario: object) -> list[LinkSchedule]:
    """The links of a :class:`~cosim_formation.scenario.schema.Scenario` with windows."""
    stop = scenario.simulation.stop_time  # type: ignore[attr-defined]
    return [LinkSchedule(k.sender, k.receiver,
                         tuple((w.start, stop if w.end is None else w.end) for w in k.down))
            for k in scenario.links]  # type: ignore[attr-defined]


def link_states(record: FlightRecord, links: Sequence[LinkSchedule], k: int) -> list[str]:
    """The state of every link at the record's step ``k`` (see the module docstring)."""
    t = float(record.time[k])
    direct = {link.receiver: link for link in links if link.sender == record.leader}
    relayed_into = {r for r, link in direct.items() if _fresher_than_direct(record, link, k)}
    return ["down" if any(a <= t < b for a, b in link.down)
            else "relayed" if link.sender != record.leader and link.receiver in relayed_into
            else "up" for link in links]


def _fresher_than_direct(record: FlightRecord, link: LinkSchedule, k: int) -> bool:
    """Whether the receiver holds data newer than its direct link's last sample."""
    t = record.time
    key = f"{link.receiver}.age_outputs"
    window = next(((a, b) for a, b in link.down if a <= t[k] < b), None)
    if window is None or key not in record.signals:
        return False
    start = int(np.searchsorted(t, window[0] - 1e-9))
    if start >= k:
        return False
    age = record.signals[key]
    # the last direct sample only grows older from the start of the window on
    return bool(age[k] < age[start] + (t[k] - t[start]) - 1e-9)


def frame_steps(record: FlightRecord, frames: int) -> np.ndarray:
    """Indices of the record shown: ``frames`` evenly spaced ones (fewer if short)."""
    n = len(record)
    return np.unique(np.linspace(0, n - 1, min(frames, n)).round().astype(int))


class _Scene:
    """The artists of one animation, how a frame moves them, and the frames' pixels.

    :meth:`freeze` draws the still background once; each :meth:`frame` then restores it
    and draws only what moves.
    """

    def __init__(self, record: FlightRecord, links: Sequence[LinkSchedule]) -> None:
        self.record, self.links = record, list(links)
        self.fig = style.new_figure(12, 6)
        self.canvas = FigureCanvasAgg(self.fig)
        self.top = self.fig.add_subplot(1, 2, 1)
        self.ax3 = self.fig.add_subplot(1, 2, 2, projection="3d")
        self.p = np.stack([record.true_positions(v) for v in record.vehicles], axis=1)
        self.index = {v: i for i, v in enumerate(record.vehicles)}
        self.ages = np.array([record.signals.get(f"{v}.age_outputs", np.zeros(len(record)))
                              for v in record.followers])
        finite = self.p[np.isfinite(self.p).all(axis=2)]
        self.norm = Normalize(0.0, max(float(np.nanmax(self.ages)) if self.ages.size else 0.0,
                                       1e-3))
        self._axes(finite)
        self._artists()
        self.fig.suptitle(f"shows: {TRUE}", fontsize=9)

    def _axes(self, points: np.ndarray) -> None:
        lo, hi = points.min(axis=0), points.max(axis=0)
        pad = 0.05 * max(float(np.max(hi - lo)), 0.2)
        self.top.set_xlim(lo[0] - pad, hi[0] + pad)
        self.top.set_ylim(lo[1] - pad, hi[1] + pad)
        self.top.set_aspect("equal", adjustable="box")
        self.top.set_xlabel("x [m]")
        self.top.set_ylabel("y [m]")
        self.top.grid(True, alpha=0.3)
        self.top.set_title("from above", fontsize=9)
        for i, a in enumerate("xyz"):
            getattr(self.ax3, f"set_{a}lim")(lo[i] - pad, hi[i] + pad)
        stretch = style.to_scale(self.ax3, points)
        self.ax3.set_xlabel("x [m]")
        self.ax3.set_ylabel("y [m]")
        self.ax3.set_zlabel("z [m]" if stretch == 1.0 else f"z [m], drawn ×{stretch:.3g}")

    def _artists(self) -> None:
        rec = self.record
        cmap = "viridis"
        self.lines2 = LineCollection([], zorder=1)
        self.lines3 = Line3DCollection([], zorder=1)
        self.top.add_collection(self.lines2)
        self.ax3.add_collection(self.lines3)
        li = self.index[rec.leader]
        self.leader2 = self.top.scatter([], [], color=style.LEADER_COLOR, marker="^", s=60,
                                        zorder=3)
        self.leader3 = self.ax3.scatter([self.p[0, li, 0]], [self.p[0, li, 1]],
                                        [self.p[0, li, 2]], color=style.LEADER_COLOR,
                                        marker="^", s=60)
        fi = [self.index[f] for f in rec.followers]
        self.fi = np.array(fi, dtype=int)
        size = 12 if len(fi) > style.MANY else 40
        self.fol2 = self.top.scatter([], [], c=[], cmap=cmap, norm=self.norm, s=size,
                                     edgecolors="k", linewidths=0.4, zorder=3)
        self.fol3 = self.ax3.scatter(self.p[0, fi, 0], self.p[0, fi, 1], self.p[0, fi, 2],
                                     c=self.ages[:, 0] if len(fi) else [], cmap=cmap,
                                     norm=self.norm, s=size, edgecolors="k", linewidths=0.4)
        bar = self.fig.colorbar(self.fol2, ax=[self.top, self.ax3], location="bottom",
                                shrink=0.5, aspect=50, pad=0.02)
        bar.set_label("age of the leader data a follower holds [s]", fontsize=8)
        self.labels = ([self.top.text(0, 0, "", fontsize=7) for _ in fi]
                       if len(rec.vehicles) <= style.MANY else [])
        self.clock = self.top.text(0.02, 0.97, "", transform=self.top.transAxes, va="top",
                                   fontsize=10, bbox={"fc": "white", "alpha": 0.8, "lw": 0})
        handles = [Line2D([], [], color=c, ls=ls, lw=w, label=f"link {s}")
                   for s, (c, ls, w) in LINK_STYLE.items()]
        handles.insert(0, Line2D([], [], color=style.LEADER_COLOR, marker="^", ls="",
                                 label=rec.leader))
        style.outside_legend(self.fig, handles)

    @property
    def moving(self) -> list[Any]:
        """The artists a frame moves (drawn over the still background, in this order)."""
        return [self.lines2, self.leader2, self.fol2, *self.labels, self.clock,
                self.lines3, self.leader3, self.fol3]

    def draw(self, k: int) -> None:
        """Move every artist to the record's step ``k``."""
        p = self.p[k]
        states = link_states(self.record, self.links, k)
        segs = [(p[self.index[link.sender]], p[self.index[link.receiver]])
                for link in self.links]
        colors = [LINK_STYLE[s][0] for s in states]
        styles: list[Any] = [LINK_STYLE[s][1] for s in states]
        widths = [LINK_STYLE[s][2] for s in states]
        self.lines2.set_segments([np.array(s)[:, :2] for s in segs])
        self.lines3.set_segments([np.array(s) for s in segs])
        for lines in (self.lines2, self.lines3):
            lines.set_color(colors)
            lines.set_linestyle(styles)
            lines.set_linewidth(widths)
        li = self.index[self.record.leader]
        self.leader2.set_offsets(p[li:li + 1, :2])
        self.leader3._offsets3d = ([p[li, 0]], [p[li, 1]], [p[li, 2]])
        ages = self.ages[:, k] if self.ages.size else np.empty(0)
        self.fol2.set_offsets(p[self.fi, :2])
        self.fol2.set_array(ages)
        self.fol3._offsets3d = (p[self.fi, 0], p[self.fi, 1], p[self.fi, 2])
        self.fol3.set_array(ages)
        for text, i, age in zip(self.labels, self.fi, ages, strict=False):
            text.set_position((p[i, 0], p[i, 1]))
            text.set_text(f" {age:.2f} s")
        self.clock.set_text(f"t = {self.record.time[k]:.2f} s")

    def freeze(self) -> None:
        """Draw the still background at :data:`DPI` once, without what moves."""
        self.fig.set_dpi(DPI)
        for artist in self.moving:
            artist.set_animated(True)  # left out of the full drawing
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)

    def frame(self, k: int) -> np.ndarray:
        """The RGBA pixels of the frame at the record's step ``k``, (height, width, 4)."""
        self.draw(k)
        self.canvas.restore_region(self.background)
        renderer = self.canvas.get_renderer()
        for artist in self.moving:
            projection = getattr(artist, "do_3d_projection", None)
            if projection is not None:
                projection()  # what Axes3D.draw does for its collections first
            artist.draw(renderer)
        return np.asarray(self.canvas.buffer_rgba()).copy()


class _Mp4:
    """An ffmpeg process that encodes raw RGBA frames to H.264."""

    def __init__(self, path: Path, *, size: tuple[int, int], fps: int) -> None:
        import subprocess

        from matplotlib import rcParams

        width, height = size
        self.path = path
        self.process = subprocess.Popen(
            [rcParams["animation.ffmpeg_path"], "-y", "-loglevel", "error", "-f", "rawvideo",
             "-vcodec", "rawvideo", "-s", f"{width}x{height}", "-pix_fmt", "rgba", "-r",
             str(fps), "-i", "pipe:", "-vcodec", "h264", "-pix_fmt", "yuv420p", str(path)],
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

    def add(self, pixels: np.ndarray) -> None:
        """Encode one frame."""
        assert self.process.stdin is not None
        self.process.stdin.write(pixels.tobytes())

    def close(self) -> None:
        """Finish the file; raise when ffmpeg failed."""
        _, err = self.process.communicate()
        if self.process.returncode != 0:
            raise RuntimeError(f"ffmpeg failed on {self.path.name}: "
                               f"{err.decode(errors='replace').strip()}")


def animate(record: FlightRecord, links: Sequence[LinkSchedule], folder: Path, *,
            frames: int = 100, fps: int = 10, mp4: bool | None = None) -> Written:
    """Write ``animation.gif`` (and ``animation.mp4``) of a flight into ``folder``.

    Parameters
    ----------
    record : FlightRecord
        The run.
    links : sequence of LinkSchedule
        The scenario's links (:func:`schedules`).
    folder : Path
        Existing output folder.
    frames : int
        Frames at most, evenly spaced over the run.
    fps : int
        Frames per second of the files.
    mp4 : bool, optional
        Also write an MP4; by default when matplotlib finds ffmpeg.

    Returns
    -------
    Written
        The files, the number of frames and the seconds it took.

    """
    from PIL import Image

    start = time.perf_counter()
    folder = Path(folder)
    steps = frame_steps(record, frames)
    scene = _Scene(record, links)
    scene.draw(int(steps[0]))
    scene.fig.draw_without_rendering()
    scene.fig.set_layout_engine("none")  # laid out once: every frame keeps the same axes
    scene.freeze()
    files = [folder / GIF]
    movie = None
    if mp4 if mp4 is not None else animation.writers.is_available("ffmpeg"):
        width, height = scene.canvas.get_width_height()
        movie = _Mp4(folder / MP4, size=(width, height), fps=fps)
        files.append(movie.path)
    images: list[Any] = []
    palette = None
    try:
        for k in steps:  # one drawing of what moves per frame, for both files
            pixels = scene.frame(int(k))
            image = Image.fromarray(pixels[:, :, :3], "RGB")
            if palette is None:  # one palette for every frame, from the first
                palette = image.quantize(256, method=Image.Quantize.MEDIANCUT)
            images.append(image.quantize(palette=palette, dither=Image.Dither.NONE))
            if movie is not None:
                movie.add(pixels)
    finally:
        if movie is not None:
            movie.close()
    images[0].save(folder / GIF, save_all=True, append_images=images[1:],
                   duration=round(1000 / fps), loop=0)
    return Written(files=files, frames=len(steps), seconds=time.perf_counter() - start)
