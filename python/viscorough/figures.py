"""The paper's Figures 2-6 (matplotlib), in its dimensionless groups (DESIGN.md §5).

Every function returns a :class:`matplotlib.figure.Figure` drawn on its own Agg
canvas: pyplot is never imported, so the user's backend, the pyplot figure
registry and the global rcParams are left as they are (the style below is
applied with ``rc_context`` while a figure is built and saved). Give ``path``
to write the figure with :func:`save_figure`.

Frame of Figs. 2-3. The gap is g = s - h + u with u positive into the solid
(DESIGN.md §1), so contact (g = 0) is where u = h - s. The figures draw the
deformed solid surface at +u~ (red, the solid fills the space above it) and the
rigid profile at h~ - s~ (blue, the rigid body fills the space below it): the
rigid profile indents the solid from below and the two curves touch exactly
where there is contact.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Mapping, Optional, Sequence, Union

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .dimensionless import dimensionless

__all__ = [
    "deformed_profile",
    "pressure_distribution",
    "pressure_map",
    "surface_section",
    "hysteresis_loops",
    "creep_curves",
    "work_bell",
    "wmax_boxplots",
    "stiffness_scatter",
    "material_fit",
    "save_figure",
]

PathLike = Union[str, Path]

# Colours of the paper: deformed solid red, rigid profile blue (Figs. 2-3); the
# box plots follow the paper's (MATLAB-style) look of Fig. 6.
SOLID_COLOUR = "#d62728"
RIGID_COLOUR = "#1f5fbf"
PRESSURE_COLOUR = "#2b2b2b"
LOOP_COLOUR = "#1a1a1a"
BELL_COLOUR = "#1f5fbf"
MEDIAN_COLOUR = "#d62728"

_STYLE = {
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9.5,
    "legend.fontsize": 8.0,
    "legend.frameon": False,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "axes.grid": False,
    "lines.linewidth": 1.2,
    "savefig.dpi": 200,
    "svg.hashsalt": "viscorough",  # stable ids: identical SVGs for identical figures
    "svg.fonttype": "path",
}

# Formats matplotlib writes that save_figure refuses (only PNG and SVG are made).
_OTHER_IMAGE_SUFFIXES = {
    ".pdf", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff", ".webp", ".pgf",
    ".raw", ".rgba", ".svgz",
}

_X_LABEL = r"$\tilde{x} = x/\lambda$"
_U_LABEL = r"$\tilde{u} = u/h_\mathrm{rms}$"
_P_LABEL = r"$\tilde{p} = p/E_0$"
_S_LABEL = r"$\tilde{s} = s/h_\mathrm{rms}$"
_LOAD_LABEL = r"$\tilde{P} = P/(E_0 h_\mathrm{rms})$"
_AREA_LABEL = r"$\tilde{a} = A/\lambda$"
_W_LABEL = r"$\tilde{W} = W/(E_0 h_\mathrm{rms}^2)$"
# On a surface (DESIGN.md section 10, viscorough.dimensionless): per unit
# lambda of the cell and over its area.
_SURFACE_LOAD_LABEL = r"$\tilde{P} = P/(E_0 h_\mathrm{rms} \lambda)$"
_SURFACE_AREA_LABEL = r"$\tilde{a} = A/(L_x L_y)$"
_SURFACE_W_LABEL = r"$\tilde{W} = W/(E_0 h_\mathrm{rms}^2 \lambda)$"


def _on_surface(result) -> bool:
    from .surface import Surface

    return isinstance(result.profile, Surface)
_WMAX_LABEL = r"$\tilde{W}_\mathrm{max}$"


def _styled(function):
    """Build the figure under the module's style without touching global rcParams."""

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with mpl.rc_context(_STYLE):
            return function(*args, **kwargs)

    return wrapper


def _new_figure(width: float, height: float) -> Figure:
    figure = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(figure)  # Agg regardless of the user's (pyplot) backend
    return figure


@_styled
def save_figure(figure: Figure, path: PathLike) -> list:
    """Write `figure` to `path`; returns the list of written paths.

    A `path` ending in .png or .svg is written as that format; any other name
    (no suffix, or one that is no image format, such as "omega_6.8") gets
    ".png" and ".svg" appended and both are written. Parent folders are created.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".png", ".svg"):
        targets = [path]
    elif suffix in _OTHER_IMAGE_SUFFIXES:
        raise ValueError(f"figures are written as .png or .svg, got {path.name!r}")
    else:
        targets = [path.with_name(path.name + suffix) for suffix in (".png", ".svg")]
    for target in targets:
        target.parent.mkdir(parents=True, exist_ok=True)
        # No date in the SVG/PNG metadata: the same figure gives the same bytes.
        metadata = {"Date": None} if target.suffix.lower() == ".svg" else None
        figure.savefig(target, format=target.suffix.lower()[1:], metadata=metadata)
    return targets


def _finish(figure: Figure, path: Optional[PathLike]) -> Figure:
    if path is not None:
        save_figure(figure, path)
    return figure


# ----------------------------------------------------------------------------
# Fields (Figs. 2-3)


def _check_fields(result) -> None:
    if result.field_times.size == 0:
        raise ValueError(
            "the result kept no fields: run vr.simulate(..., keep_fields='last-cycle') "
            "(or 'all', or a list of times) to draw the deformed profile"
        )


def _nearest_field(field_times: np.ndarray, time: float) -> int:
    return int(np.abs(field_times - float(time)).argmin())


def _surfaces(dimless, index: int):
    """Deformed solid u~ and rigid profile h~ - s~ of kept field `index`."""
    separation = float(np.interp(dimless.field_times[index], dimless.time,
                                 dimless.separation))
    return dimless.displacement[index], dimless.heights - separation, separation


def _omega(result) -> Optional[float]:
    omega = getattr(result.law, "omega", None)
    if omega is None or not result.material.times:
        return None
    return float(omega * result.material.times[0])


def _periodic_extension(x: np.ndarray, *columns: np.ndarray):
    """x~ over three periods [-1, 2) and the columns repeated: windows may wrap."""
    extended_x = np.concatenate([x - 1.0, x, x + 1.0])
    return (extended_x,) + tuple(np.tile(column, 3) for column in columns)


def _auto_window(x: np.ndarray, pressure: np.ndarray, rigid: np.ndarray):
    """A window around the contact cluster that carries the largest load.

    Clusters are runs of p > 0, taken periodically; without contact, the window
    is centred on the highest point of the rigid profile.
    """
    n = x.size
    contact = pressure > 0
    if contact.all():
        return (0.0, 1.0)
    if not contact.any():
        centre, width = float(x[np.argmax(rigid)]), 0.0
    else:
        shift = int(np.argmin(contact))  # a point out of contact: no run wraps
        rolled = np.roll(contact, -shift)
        starts = rolled & ~np.roll(rolled, 1)
        labels = np.cumsum(starts) * rolled
        loads = np.bincount(labels, weights=np.roll(pressure, -shift))
        members = np.flatnonzero(labels == 1 + int(np.argmax(loads[1:])))
        centre = float(((members.mean() + shift) % n) / n)
        width = members.size / n
    half = 0.5 * float(np.clip(3.0 * width, 0.012, 0.25))
    return (centre - half, centre + half)


def _check_window(window) -> tuple:
    window = np.asarray(window, dtype=float)
    valid = window.shape == (2,) and np.all(np.isfinite(window))
    if not valid or window[1] <= window[0]:
        raise ValueError(
            f"a zoom window is a pair (x~0, x~1) with x~0 < x~1, got {window.tolist()}"
        )
    return float(window[0]), float(window[1])


def _surface_limits(solid: np.ndarray, rigid: np.ndarray, margin: float = 0.08):
    low, high = float(rigid.min()), float(solid.max())
    pad = margin * max(high - low, 1e-12)
    return low - pad, high + pad


def _draw_surfaces(ax, x, solid, rigid, limits, labels=True) -> None:
    """The solid (filled above its surface) and the rigid body (filled below)."""
    low, high = limits
    ax.fill_between(x, solid, high, color=SOLID_COLOUR, alpha=0.10, linewidth=0)
    ax.fill_between(x, low, rigid, color=RIGID_COLOUR, alpha=0.14, linewidth=0)
    ax.plot(x, rigid, color=RIGID_COLOUR, lw=0.9, gid="rigid",
            label=r"rigid profile $\tilde{h} - \tilde{s}$" if labels else None)
    ax.plot(x, solid, color=SOLID_COLOUR, lw=1.0, gid="solid",
            label=r"deformed solid $\tilde{u}$" if labels else None)
    ax.set_ylim(low, high)


def _in_window(dimless, index, window):
    """x~, u~, h~ - s~ and p~ of field `index` on the samples in `window`."""
    solid, rigid, _ = _surfaces(dimless, index)
    x, solid, rigid, pressure = _periodic_extension(
        dimless.x, solid, rigid, dimless.pressure[index]
    )
    step = dimless.x[1] - dimless.x[0]
    inside = (x >= window[0] - step) & (x <= window[1] + step)
    return x[inside], solid[inside], rigid[inside], pressure[inside]


def _draw_zoom(ax, dimless, index, window, limits=None, pressure_axis=None) -> None:
    x, solid, rigid, pressure = _in_window(dimless, index, window)
    if limits is None:
        limits = _surface_limits(solid, rigid)
    _draw_surfaces(ax, x, solid, rigid, limits, labels=False)
    ax.set_xlim(*window)
    if pressure_axis is not None:
        # Steps: the pressure is uniform on each element (paper Eq. 7).
        pressure_axis.fill_between(x, 0.0, pressure, step="mid",
                                   color=PRESSURE_COLOUR, alpha=0.15, linewidth=0)
        pressure_axis.plot(x, pressure, color=PRESSURE_COLOUR, lw=1.0,
                           drawstyle="steps-mid", gid="pressure")
        pressure_axis.set_xlim(*window)
        pressure_axis.set_ylim(bottom=0.0)


def _mark_window(ax, window) -> None:
    """Shade the zoom window on the full-period axis (and its periodic images)."""
    for offset in (-1.0, 0.0, 1.0):
        ax.axvspan(window[0] + offset, window[1] + offset, color="0.5", alpha=0.15,
                   linewidth=0)
    ax.set_xlim(0.0, 1.0)


def _default_frame_times(field_times: np.ndarray, count: int = 6) -> np.ndarray:
    """Up to `count` kept times evenly over the kept range, ending at the last.

    The first kept field is skipped when there are more than `count`: over a
    kept cycle it has the same phase as the last one.
    """
    if field_times.size <= count:
        return field_times.copy()
    picks = np.round(np.linspace(0, field_times.size - 1, count + 1)[1:]).astype(int)
    return field_times[picks]


@_styled
def deformed_profile(
    result,
    times: Optional[Sequence[float]] = None,
    zoom_windows=None,
    path: Optional[PathLike] = None,
    *,
    main_time: Optional[float] = None,
) -> Figure:
    """Fig. 2: the deformed solid u~(x~) (red) indented by the rigid profile (blue).

    The full-size axis shows one period at `main_time` (t~ = t/tau, nearest kept
    field; default the last kept field); below it, one zoom frame per entry of
    `times` (t~ values, nearest kept fields; default up to 6 kept times spread
    over the kept range, i.e. over the last cycle for keep_fields="last-cycle").

    zoom_windows: None (a window around the contact cluster that carries the
    largest load at `main_time`, the same for every frame, so that the frames
    show how one region is indented and released over the cycle), one pair
    (x~0, x~1) for all frames, or one pair per frame. Windows may cross the
    period ends (the profile is periodic).
    """
    _check_fields(result)
    dimless = dimensionless(result)
    field_times = dimless.field_times
    main = field_times.size - 1 if main_time is None else _nearest_field(
        field_times, main_time)
    frame_times = (_default_frame_times(field_times) if times is None
                   else np.atleast_1d(np.asarray(times, dtype=float)))
    if frame_times.ndim != 1 or frame_times.size == 0:
        raise ValueError("times must be a non-empty 1D sequence of t~ values")
    frames = [_nearest_field(field_times, t) for t in frame_times]

    solid, rigid, separation = _surfaces(dimless, main)
    if zoom_windows is None:
        windows = [_auto_window(dimless.x, dimless.pressure[main], rigid)] * len(frames)
    else:
        given = np.asarray(zoom_windows, dtype=float)
        if given.shape == (2,):
            windows = [_check_window(given)] * len(frames)
        elif given.ndim == 2 and given.shape == (len(frames), 2):
            windows = [_check_window(window) for window in given]
        else:
            raise ValueError(
                "zoom_windows must be None, one pair (x~0, x~1) or one pair per frame "
                f"({len(frames)} frames), got an array of shape {given.shape}"
            )

    columns = min(3, len(frames))
    rows = -(-len(frames) // columns)
    figure = _new_figure(7.2, 2.9 + 1.75 * rows)
    grid = figure.add_gridspec(1 + rows, columns, height_ratios=[1.7] + [1.0] * rows)
    ax = figure.add_subplot(grid[0, :])
    _draw_surfaces(ax, dimless.x, solid, rigid, _surface_limits(solid, rigid))
    for window in dict.fromkeys(windows):
        _mark_window(ax, window)
    omega = _omega(result)
    state = (rf"$\tilde{{t}}$ = {field_times[main]:.3f}, "
             rf"$\tilde{{s}}$ = {separation:.3f}")
    if omega is not None:
        state += rf", $\Omega$ = {omega:.3g}"
    ax.set_title(f"Deformed profile over one period ({state})")
    ax.set_xlabel(_X_LABEL)
    ax.set_ylabel(_U_LABEL)
    ax.legend(loc="upper right", ncols=2, frameon=True, framealpha=0.85,
              edgecolor="none")

    # Frames that share a window share their u~ range: changes show at a glance.
    limits = {}
    for frame, window in zip(frames, windows):
        _, solid_part, rigid_part, _ = _in_window(dimless, frame, window)
        low, high = _surface_limits(solid_part, rigid_part)
        old_low, old_high = limits.get(window, (low, high))
        limits[window] = (min(low, old_low), max(high, old_high))
    for number, (frame, window) in enumerate(zip(frames, windows)):
        zoom = figure.add_subplot(grid[1 + number // columns, number % columns])
        _draw_zoom(zoom, dimless, frame, window, limits=limits[window])
        frame_separation = _surfaces(dimless, frame)[2]
        zoom.set_title(rf"$\tilde{{t}}$ = {field_times[frame]:.3f}, "
                       rf"$\tilde{{s}}$ = {frame_separation:.3f}", fontsize=8.5)
        zoom.tick_params(labelsize=7.5)
        if number + columns >= len(frames):  # no frame below this one
            zoom.set_xlabel(_X_LABEL)
        if number % columns == 0:
            zoom.set_ylabel(_U_LABEL)
    return _finish(figure, path)


@_styled
def pressure_distribution(
    result,
    time: Optional[float] = None,
    zoom=None,
    path: Optional[PathLike] = None,
) -> Figure:
    """Fig. 3: the deformed profile and, zoomed, the contact pressure p~ = p/E0.

    time: t~ of the field shown (nearest kept field); default the kept field with
    the largest load. zoom: window (x~0, x~1); default a window around the
    contact cluster that carries the largest load. Three axes: the full period,
    the surfaces in the window and p~ in the window (sharing x~).
    """
    _check_fields(result)
    dimless = dimensionless(result)
    field_times = dimless.field_times
    if time is None:
        field_loads = np.interp(field_times, dimless.time, dimless.load)
        index = int(np.argmax(field_loads))
    else:
        index = _nearest_field(field_times, time)
    solid, rigid, separation = _surfaces(dimless, index)
    window = (_auto_window(dimless.x, dimless.pressure[index], rigid) if zoom is None
              else _check_window(zoom))

    figure = _new_figure(7.2, 6.4)
    grid = figure.add_gridspec(3, 1, height_ratios=[1.25, 1.0, 1.0])
    ax = figure.add_subplot(grid[0])
    _draw_surfaces(ax, dimless.x, solid, rigid, _surface_limits(solid, rigid))
    _mark_window(ax, window)
    load = float(np.interp(field_times[index], dimless.time, dimless.load))
    ax.set_title(rf"Deformed profile at $\tilde{{t}}$ = {field_times[index]:.3f} "
                 rf"($\tilde{{s}}$ = {separation:.3f}, $\tilde{{P}}$ = {load:.3g})")
    ax.set_xlabel(_X_LABEL)
    ax.set_ylabel(_U_LABEL)
    ax.legend(loc="upper right", ncols=2, frameon=True, framealpha=0.85,
              edgecolor="none")

    surfaces = figure.add_subplot(grid[1])
    pressure = figure.add_subplot(grid[2], sharex=surfaces)
    _draw_zoom(surfaces, dimless, index, window, pressure_axis=pressure)
    surfaces.set_title(rf"Zoom: $\tilde{{x}}$ in [{window[0]:.3f}, {window[1]:.3f}]")
    surfaces.set_ylabel(_U_LABEL)
    surfaces.tick_params(labelbottom=False)
    pressure.set_title("Contact pressure in the zoom window")
    pressure.set_xlabel(_X_LABEL)
    pressure.set_ylabel(_P_LABEL)
    return _finish(figure, path)


def _surface_field(result, time: Optional[float], drawing: str, instead: str):
    """(dimensionless groups, kept-field index) of a Surface's Result at t~ =
    time (nearest kept field; None: the kept field with the largest load)."""
    from .surface import Surface

    if not isinstance(result.profile, Surface):
        raise ValueError(f"{drawing} draws a Result of a viscorough.Surface; for a "
                         f"profile use {instead}")
    _check_fields(result)
    dimless = dimensionless(result)
    field_times = dimless.field_times
    if time is None:
        return dimless, int(np.argmax(np.interp(field_times, dimless.time,
                                                dimless.load)))
    return dimless, _nearest_field(field_times, time)


def _draw_pressure_map(figure, ax, dimless, field: int) -> None:
    """p~ of a kept field over the cell (x~ along the horizontal axis), out of
    contact left white, with its colour bar."""
    x, y = dimless.x, dimless.y
    spacing = (x[1] - x[0], y[1] - y[0])
    extent = (-0.5 * spacing[0], x[-1] + 0.5 * spacing[0],
              -0.5 * spacing[1], y[-1] + 0.5 * spacing[1])
    # heights[i, j] is at (x_i, y_j): the transpose puts x along the horizontal.
    image = ax.imshow(np.ma.masked_less_equal(dimless.pressure[field], 0.0).T,
                      origin="lower", extent=extent, cmap="viridis",
                      interpolation="nearest")
    ax.set_facecolor("white")
    ax.set_aspect("equal")
    figure.colorbar(image, ax=ax, shrink=0.85).set_label(_P_LABEL)
    ax.set_xlabel(_X_LABEL)
    ax.set_ylabel(r"$\tilde{y} = y/\lambda$")


@_styled
def pressure_map(result, time: Optional[float] = None,
                 path: Optional[PathLike] = None) -> Figure:
    """The contact pressure p~ = p/E0 over one cell of a surface (the areal
    Fig. 3), at t~ = `time` (the nearest kept field; default the kept field with
    the largest load). Elements out of contact are left white; axes x~ = x/lambda
    and y~ = y/lambda (DESIGN.md section 10)."""
    dimless, index = _surface_field(result, time, "pressure_map",
                                    "pressure_distribution")
    figure = _new_figure(5.6, 4.8)
    ax = figure.add_subplot()
    _draw_pressure_map(figure, ax, dimless, index)
    field_times = dimless.field_times
    separation = float(np.interp(field_times[index], dimless.time, dimless.separation))
    load = float(np.interp(field_times[index], dimless.time, dimless.load))
    fraction = float(np.count_nonzero(dimless.pressure[index] > 0)
                     / dimless.pressure[index].size)
    ax.set_title(rf"Contact pressure at $\tilde{{t}}$ = {field_times[index]:.3f} "
                 rf"($\tilde{{s}}$ = {separation:.3f}, $\tilde{{P}}$ = {load:.3g}, "
                 rf"$A/(L_x L_y)$ = {fraction:.3f})")
    return _finish(figure, path)


@_styled
def surface_section(result, time: Optional[float] = None, index: Optional[int] = None,
                    axis: int = 1, path: Optional[PathLike] = None) -> Figure:
    """The areal Fig. 2: a cross-section of the deformed surface of a Surface's
    Result, the solid u~ (red) indented by the rigid surface h~ - s~ (blue)
    along one grid line, under the contact-pressure map with the line marked.

    time: t~ of the field (nearest kept; default the kept field with the
    largest load). axis=1: the line heights[index, :] along y (x = x_index);
    axis=0: heights[:, index] along x. index: default the line that carries the
    largest load at that time.
    """
    if axis not in (0, 1):
        raise ValueError(f"axis must be 0 (a line along x) or 1 (along y), got {axis!r}")
    dimless, field = _surface_field(result, time, "surface_section", "deformed_profile")
    pressure = dimless.pressure[field]
    lines = pressure.shape[1 - axis]
    if index is None:
        index = int(np.argmax(pressure.sum(axis=axis)))
    elif not (isinstance(index, (int, np.integer)) and 0 <= index < lines):
        raise ValueError(f"index must be an integer in [0, {lines - 1}], got {index!r}")
    solid, rigid, separation = _surfaces(dimless, field)
    take = (lambda values: values[index, :]) if axis == 1 else (
        lambda values: values[:, index])
    along = dimless.y if axis == 1 else dimless.x
    across = dimless.x if axis == 1 else dimless.y

    figure = _new_figure(7.2, 6.6)
    grid = figure.add_gridspec(2, 1, height_ratios=[1.5, 1.0])
    ax = figure.add_subplot(grid[0])
    _draw_pressure_map(figure, ax, dimless, field)
    if axis == 1:
        ax.axvline(across[index], color=SOLID_COLOUR, lw=1.0, gid="section")
    else:
        ax.axhline(across[index], color=SOLID_COLOUR, lw=1.0, gid="section")
    ax.set_title(rf"Contact pressure at $\tilde{{t}}$ = {dimless.field_times[field]:.3f} "
                 rf"($\tilde{{s}}$ = {separation:.3f}); the section in red")
    section = figure.add_subplot(grid[1])
    line_solid, line_rigid = take(solid), take(rigid)
    _draw_surfaces(section, along, line_solid, line_rigid,
                   _surface_limits(line_solid, line_rigid))
    name = r"\tilde{x}" if axis == 1 else r"\tilde{y}"
    section.set_title(rf"Deformed surface along ${name}$ = {across[index]:.3f}")
    section.set_xlabel(r"$\tilde{y} = y/\lambda$" if axis == 1 else _X_LABEL)
    section.set_ylabel(_U_LABEL)
    section.legend(loc="upper right", ncols=2, frameon=True, framealpha=0.85,
                   edgecolor="none")
    return _finish(figure, path)


# ----------------------------------------------------------------------------
# Loops (Fig. 4)


def _direction_arrows(ax, x: np.ndarray, y: np.ndarray, colour: str) -> None:
    """Arrow heads along the loop, pointing the way time runs."""
    n = x.size - 1
    for fraction in (0.125, 0.375, 0.625, 0.875):
        start = int(round(fraction * n))
        end = min(start + max(1, n // 32), n)
        ax.annotate("", xy=(x[end], y[end]), xytext=(x[start], y[start]),
                    arrowprops=dict(arrowstyle="-|>", color=colour, lw=0.0,
                                    mutation_scale=13, shrinkA=0, shrinkB=0))


@_styled
def hysteresis_loops(result, path: Optional[PathLike] = None) -> Figure:
    """Fig. 4: loops over the last complete cycle: (a) s~ against P~, (b) a~
    against P~, (c) a~ against s~. Arrows show the way the cycle runs; the dot
    marks its start (s~ = s~0, loading first: s~ = s~0 - ds~ sin(Omega t~))."""
    dimless = dimensionless(result)
    try:
        cycle = result.last_cycle()
    except (ValueError, IndexError) as error:
        raise ValueError(
            "hysteresis loops need a complete cycle of a periodic law (simulate "
            "with a SinusoidalSeparation and at least one full cycle)"
        ) from error
    load = dimless.load[cycle]
    separation = dimless.separation[cycle]
    area = dimless.contact_fraction[cycle]
    time = dimless.time[cycle]

    figure = _new_figure(10.0, 3.4)
    axes = figure.subplots(1, 3)
    surface = _on_surface(result)
    load_label = _SURFACE_LOAD_LABEL if surface else _LOAD_LABEL
    area_label = _SURFACE_AREA_LABEL if surface else _AREA_LABEL
    panels = (
        (load, separation, load_label, _S_LABEL,
         r"(a) $\tilde{s}$ against $\tilde{P}$"),
        (load, area, load_label, area_label, r"(b) $\tilde{a}$ against $\tilde{P}$"),
        (separation, area, _S_LABEL, area_label,
         r"(c) $\tilde{a}$ against $\tilde{s}$"),
    )
    for ax, (x, y, x_label, y_label, title) in zip(axes, panels):
        ax.plot(x, y, color=LOOP_COLOUR, lw=1.2, gid="loop",
                label=rf"cycle $\tilde{{t}}$ = {time[0]:.3g}–{time[-1]:.3g}")
        _direction_arrows(ax, x, y, LOOP_COLOUR)
        ax.plot(x[:1], y[:1], "o", color=SOLID_COLOUR, ms=4.5, gid="start",
                label="start of the cycle")
        ax.set_xlabel(x_label)
        ax.set_ylabel(y_label)
        ax.set_title(title)
    axes[0].legend(loc="upper right")
    if dimless.dissipated_work.size:
        axes[0].text(0.04, 0.05,
                     rf"$\tilde{{W}} = \oint \tilde{{P}}\,d(-\tilde{{s}})$ = "
                     f"{dimless.dissipated_work[-1]:.4g}",
                     transform=axes[0].transAxes, fontsize=8.5)
    omega = _omega(result)
    if omega is not None:
        figure.suptitle(rf"Hysteresis over the last cycle ($\Omega$ = {omega:.3g})",
                        fontsize=10)
    return _finish(figure, path)


def creep_curves(result, correspondence=None, path: Optional[PathLike] = None) -> Figure:
    """A creep test (load control, e.g. a step load held): (a) s~ and (b) a~
    against t~. correspondence: optional {"time", "separation", "contact_area"}
    (SI arrays) drawn as markers, e.g. the elastic solutions at the modulus
    1/J(t) that Lee-Radok's correspondence predicts while the contact grows."""
    dimless = dimensionless(result)
    h_rms = result.profile.h_rms
    tau = result.material.times[0] if result.material.times else 1.0
    figure = _new_figure(7.4, 3.2)
    axes = figure.subplots(1, 2)
    panels = ((dimless.separation, _S_LABEL, "separation", h_rms,
               r"(a) mean gap $\tilde{s}(\tilde{t})$"),
              (dimless.contact_fraction, _AREA_LABEL, "contact_area",
               result.profile.length, r"(b) contact area $\tilde{a}(\tilde{t})$"))
    for ax, (values, label, key, unit, title) in zip(axes, panels):
        ax.plot(dimless.time, values, color=SOLID_COLOUR, lw=1.3, gid="creep",
                label="viscorough (load control)")
        if correspondence is not None:
            ax.plot(np.asarray(correspondence["time"]) / tau,
                    np.asarray(correspondence[key]) / unit, "o", mfc="none",
                    color=RIGID_COLOUR, ms=4.5, gid="correspondence",
                    label=r"elastic at $E = 1/J(t)$")
        ax.set_xlabel(r"$\tilde{t} = t/\tau$")
        ax.set_ylabel(label)
        ax.set_title(title)
    axes[0].legend(loc="upper right")
    load = float(np.max(dimless.load))
    figure.suptitle(rf"Creep under a held load ($\tilde{{P}}$ = {load:.3g})",
                    fontsize=10)
    return _finish(figure, path)


# ----------------------------------------------------------------------------
# Statistics over realizations (Figs. 5-6)


def _column_statistics(work: np.ndarray):
    """Mean, std, 5th/95th percentiles over realizations (rows), NaN-aware.

    Columns without any finite value give NaN (no warning).
    """
    finite = np.isfinite(work)
    count = finite.sum(axis=0)
    statistics = np.full((4, work.shape[1]), np.nan)
    for column in np.flatnonzero(count):
        values = work[finite[:, column], column]
        statistics[:, column] = (values.mean(), values.std(),
                                 *np.percentile(values, [5.0, 95.0]))
    return statistics, count


@_styled
def work_bell(omega, work, path: Optional[PathLike] = None,
              surface: bool = False) -> Figure:
    """Fig. 5: dissipated work W~ against Omega = omega tau (log axis).

    surface: W~ of areal surfaces, labelled W/(E0 h_rms^2 lambda).

    work: shape (n_omega,) for one realization or (n_realizations, n_omega);
    NaN marks a case not computed. Drawn: the mean over realizations, the band
    between the 5th and 95th percentiles and the band mean +- 1 standard
    deviation; the maximum of the mean is marked.
    """
    omega = np.asarray(omega, dtype=float)
    work = np.asarray(work, dtype=float)
    if omega.ndim != 1 or omega.size == 0:
        raise ValueError("omega must be a non-empty 1D array")
    if not np.all(np.isfinite(omega) & (omega > 0)):
        raise ValueError("omega must be finite and > 0 (log axis)")
    if work.ndim == 1:
        work = work[None, :]
    if work.ndim != 2 or work.shape[1] != omega.size:
        raise ValueError(
            f"work must have shape (n_omega,) or (n_realizations, n_omega) with "
            f"n_omega = {omega.size}, got {np.shape(work)}"
        )
    order = np.argsort(omega)
    omega, work = omega[order], work[:, order]
    (mean, std, low, high), count = _column_statistics(work)
    realizations = work.shape[0]

    figure = _new_figure(5.6, 3.9)
    ax = figure.add_subplot()
    if realizations > 1:
        ax.fill_between(omega, low, high, color=BELL_COLOUR, alpha=0.13, linewidth=0,
                        gid="band-percentile",
                        label="5–95 % of realizations")
        ax.fill_between(omega, mean - std, mean + std, color=BELL_COLOUR, alpha=0.28,
                        linewidth=0, gid="band-std", label=r"mean $\pm$ 1 std")
        label = f"mean over {realizations} realizations"
    else:
        label = "one realization"
    ax.plot(omega, mean, "-o", color=BELL_COLOUR, ms=3.0, lw=1.4, gid="mean",
            label=label)
    if np.any(count):
        peak = int(np.nanargmax(mean))
        ax.plot(omega[peak], mean[peak], "*", color=SOLID_COLOUR, ms=9, gid="peak",
                label=rf"largest on the grid: $\tilde{{W}}$ = {mean[peak]:.3g} "
                      rf"at $\Omega$ = {omega[peak]:.3g}")
    ax.set_xscale("log")
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel(r"$\Omega = \omega\tau$")
    ax.set_ylabel(_SURFACE_W_LABEL if surface else _W_LABEL)
    ax.set_title("Dissipated work per cycle against frequency")
    ax.legend(loc="upper left")
    return _finish(figure, path)


_PARAMETERS = {
    # name: (axis label with units, panel title)
    "h_rms": (r"$h_\mathrm{rms}$ (µm)", "rms height"),
    "m2": (r"$m_2$", "mean square slope"),
    "hurst": (r"Hurst exponent $H$", "Hurst exponent"),
}


def _tick_text(name: str, value: float) -> str:
    if name == "m2":
        exponent = int(np.floor(np.log10(abs(value)))) if value != 0 else 0
        mantissa = value / 10.0**exponent
        if np.isclose(mantissa, 1.0):
            return rf"$10^{{{exponent}}}$"
        return rf"${mantissa:.3g}\times10^{{{exponent}}}$"
    return f"{value:.3g}"


def _parameter_values(name: str, values: np.ndarray) -> np.ndarray:
    """Values shown on the axis: h_rms in µm (given in m, SI; values that are
    all >= 1e-2 are taken as already in µm, no realistic h_rms is 1 cm)."""
    if name == "h_rms" and np.all(np.abs(values) < 1e-2):
        return values * 1e6
    return values


@_styled
def wmax_boxplots(groups: Mapping[str, Mapping[float, Sequence[float]]],
                  path: Optional[PathLike] = None) -> Figure:
    """Fig. 6: box plots of W~_max over realizations, one panel per parameter.

    groups: {"h_rms" | "m2" | "hurst" | other name: {value: W~_max of each
    realization}}; h_rms values in m (SI), shown in µm. As in the paper's
    caption: the central mark is the median, the box edges the 25th and 75th
    percentiles, the whiskers reach the most extreme data within 1.5 IQR of the
    box, and the points beyond are outliers drawn as '+'. NaN values are left
    out. The panels share the W~_max axis so that the groups compare at a glance.
    """
    if not groups:
        raise ValueError("groups is empty: give at least one parameter")
    names = [name for name in _PARAMETERS if name in groups]
    names += [name for name in groups if name not in _PARAMETERS]
    figure = _new_figure(max(3.4, 3.0 * len(names)), 3.6)
    axes = np.atleast_1d(figure.subplots(1, len(names), sharey=True, squeeze=False)[0])
    for ax, name in zip(axes, names):
        group = groups[name]
        if not group:
            raise ValueError(f"group {name!r} has no values")
        keys = sorted(group, key=float)
        data = []
        for key in keys:
            values = np.asarray(group[key], dtype=float).ravel()
            values = values[np.isfinite(values)]
            if values.size == 0:
                raise ValueError(f"group {name!r}, value {key!r}: no finite W~_max")
            data.append(values)
        shown = _parameter_values(name, np.asarray(keys, dtype=float))
        positions = np.arange(1, len(keys) + 1)
        boxes = ax.boxplot(
            data, positions=positions, whis=1.5, widths=0.5, manage_ticks=False,
            boxprops=dict(color=BELL_COLOUR, lw=1.0),
            medianprops=dict(color=MEDIAN_COLOUR, lw=1.4),
            whiskerprops=dict(color="black", lw=0.9, ls="--"),
            capprops=dict(color="black", lw=0.9),
            flierprops=dict(marker="+", markeredgecolor=MEDIAN_COLOUR, markersize=6,
                            linestyle="none"),
        )
        for role in ("boxes", "medians", "whiskers", "caps", "fliers"):
            for artist in boxes[role]:
                artist.set_gid(role)
        ax.set_xticks(positions, [_tick_text(name, value) for value in shown])
        ax.set_xlim(0.4, len(keys) + 0.6)
        label, title = _PARAMETERS.get(name, (name, name))
        ax.set_xlabel(label)
        counts = sorted({values.size for values in data})
        count_text = "/".join(str(count) for count in counts)
        ax.set_title(f"{title} ({count_text} realizations each)")
    axes[0].set_ylabel(_WMAX_LABEL)
    figure.suptitle(r"Maximum dissipated work $\tilde{W}_\mathrm{max}$ over "
                    "realizations", fontsize=10)
    return _finish(figure, path)


_K_LABEL = r"$\tilde{k} = -(1/E)\,\mathrm{d}P/\mathrm{d}s$"
_SURFACE_K_LABEL = r"$\tilde{k} = -(\lambda/(E L_x L_y))\,\mathrm{d}P/\mathrm{d}s$"
_SURFACE_WMAX_LABEL = (r"$\tilde{W}_\mathrm{max}$, $\tilde{W} = W/(E_0 "
                       r"h_\mathrm{rms}^2 \lambda)$")
_LINE_WMAX_LABEL = r"$\tilde{W}_\mathrm{max}$, $\tilde{W} = W/(E_0 h_\mathrm{rms}^2)$"


@_styled
def stiffness_scatter(stiffness, work_max, hurst=None, path: Optional[PathLike] = None,
                      surface: bool = False) -> Figure:
    """W~_max against the contact stiffness k~ at the mean gap, one point per
    case, coloured by the Hurst exponent (issue 16: the linear-response
    estimate W~ = pi k~ (E''/E0) ds~^2 ties the two).

    stiffness, work_max: k~ and W~_max of each case (equal shapes, flattened);
    hurst: H of each case (None or NaN: one colour, no legend). Cases where
    either value is NaN are left out. surface: the axes name a surface's
    groups (per unit lambda of the cell). Each H value is one scatter (gid
    "H=<value>", or "cases" without H), in increasing H.
    """
    stiffness = np.asarray(stiffness, dtype=float).ravel()
    work_max = np.asarray(work_max, dtype=float).ravel()
    if stiffness.shape != work_max.shape:
        raise ValueError(f"stiffness and work_max must have the same size, got "
                         f"{stiffness.size} and {work_max.size}")
    hurst = (np.full(stiffness.shape, np.nan) if hurst is None else
             np.asarray(hurst, dtype=float).ravel())
    if hurst.shape != stiffness.shape:
        raise ValueError(f"hurst must have one value per case ({stiffness.size}), "
                         f"got {hurst.size}")
    kept = np.isfinite(stiffness) & np.isfinite(work_max)
    if not np.any(kept):
        raise ValueError("no case has both a finite stiffness and a finite W~_max")
    figure = _new_figure(4.4, 3.6)
    ax = figure.subplots()
    values = np.unique(hurst[kept & np.isfinite(hurst)])
    colours = mpl.colormaps["viridis"](np.linspace(0.0, 0.9, max(values.size, 1)))
    for colour, value in zip(colours, values):
        chosen = kept & (hurst == value)
        ax.scatter(stiffness[chosen], work_max[chosen], s=14, color=colour,
                   alpha=0.8, linewidths=0, label=f"$H$ = {value:.3g}",
                   gid=f"H={value:g}")
    rest = kept & ~np.isfinite(hurst)
    if np.any(rest):
        ax.scatter(stiffness[rest], work_max[rest], s=14, color=BELL_COLOUR,
                   alpha=0.8, linewidths=0, gid="cases")
    if values.size:
        ax.legend(loc="best")
    ax.set_xlabel(_SURFACE_K_LABEL if surface else _K_LABEL)
    ax.set_ylabel(_SURFACE_WMAX_LABEL if surface else _LINE_WMAX_LABEL)
    ax.set_title(r"$\tilde{W}_\mathrm{max}$ against the contact stiffness at "
                 rf"$\tilde{{s}}_0$ ({int(kept.sum())} cases)")
    return _finish(figure, path)


# ----------------------------------------------------------------------------
# Materials (DESIGN.md section 11)


def _fit_frequencies(material, data) -> np.ndarray:
    """A dense omega grid over the data (a little beyond), else over the
    material's relaxation times (0.1/rho_max .. 10/rho_min)."""
    if data is not None:
        low, high = np.min(data.frequency), np.max(data.frequency)
        low, high = low / 10.0**0.25, high * 10.0**0.25
    else:
        _, times = material.relaxation_terms()
        low, high = ((0.1 / times.max(), 10.0 / times.min()) if times.size
                     else (1e-3, 1e3))
    return np.logspace(np.log10(low), np.log10(high), 400)


@_styled
def material_fit(fit, data=None, master=None,
                 path: Optional[PathLike] = None) -> Figure:
    """A fitted material against the data: (a) E' and E'' over omega (log-log),
    (b) tan delta = E''/E' over omega (log-x), fitted lines and data points.

    fit: a :class:`viscorough.MaterialFit` (or a Material). data: the points it
    was fitted to, anything with frequency (rad/s), storage and loss (Pa): a
    DmaData or a MasterCurve (default: master, when given). master: a
    :class:`viscorough.MasterCurve`, adding (c) its isotherms as measured and
    (d) the same shifted to omega a_T at T_ref with the fit, coloured by
    temperature.
    """
    material = getattr(fit, "material", fit)
    if data is None:
        data = master
    omega = _fit_frequencies(material, data)
    modulus = material.complex_modulus(omega)
    figure = _new_figure(9.6, 7.4 if master is not None else 3.7)
    if master is not None:
        (moduli_ax, tan_ax), (measured_ax, shifted_ax) = figure.subplots(2, 2)
    else:
        moduli_ax, tan_ax = figure.subplots(1, 2)
    for ax, values, colour, label, name in (
            (moduli_ax, modulus.real, RIGID_COLOUR, "E'", "storage"),
            (moduli_ax, modulus.imag, SOLID_COLOUR, "E''", "loss")):
        ax.plot(omega, values, "-", color=colour, lw=1.3, gid=f"{name}-fit",
                label=f"${label}$ fit")
    tan_ax.plot(omega, modulus.imag / modulus.real, "-", color=LOOP_COLOUR, lw=1.3,
                gid="tan-delta-fit", label=r"fit")
    if data is not None:
        frequency = np.asarray(data.frequency)
        storage, loss = np.asarray(data.storage), np.asarray(data.loss)
        moduli_ax.plot(frequency, storage, "o", ms=3.0, mfc="none", color=RIGID_COLOUR,
                       gid="storage-data", label="$E'$ data")
        moduli_ax.plot(frequency, loss, "s", ms=3.0, mfc="none", color=SOLID_COLOUR,
                       gid="loss-data", label="$E''$ data")
        tan_ax.plot(frequency, loss / storage, "o", ms=3.0, mfc="none",
                    color="#7f7f7f", gid="tan-delta-data", label="data")
    x_label = (r"$\omega a_T$ (rad/s)" if master is not None and data is master
               else r"$\omega$ (rad/s)")
    moduli_ax.set_xscale("log")
    moduli_ax.set_yscale("log")
    moduli_ax.set_xlabel(x_label)
    moduli_ax.set_ylabel(r"$E'$, $E''$ (Pa)")
    moduli_ax.set_title("(a) storage and loss moduli")
    moduli_ax.legend(loc="lower right")
    tan_ax.set_xscale("log")
    tan_ax.set_xlabel(x_label)
    tan_ax.set_ylabel(r"$\tan\delta = E''/E'$")
    tan_ax.set_title(r"(b) loss tangent")
    tan_ax.legend(loc="upper right")
    if master is not None:
        _draw_master(figure, measured_ax, shifted_ax, master, omega, modulus)
    title = f"Generalized Maxwell solid, {len(material.relaxation_terms()[0])} terms"
    if hasattr(fit, "residual"):
        title += f", rms relative residual {fit.residual:.2%}"
    figure.suptitle(title, fontsize=10)
    return _finish(figure, path)


def _draw_master(figure, measured_ax, shifted_ax, master, omega, modulus) -> None:
    """(c) the isotherms at their measured omega, (d) at omega a_T with the fit."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    temperatures = np.asarray(master.isotherm_temperatures, dtype=float)
    colour_map = mpl.colormaps["coolwarm"]
    norm = Normalize(temperatures.min(), temperatures.max()
                     if temperatures.max() > temperatures.min() else
                     temperatures.min() + 1.0)
    for temperature in temperatures:
        rows = np.asarray(master.temperature) == temperature
        colour = colour_map(norm(temperature))
        for ax, frequency in ((measured_ax, master.measured_frequency),
                              (shifted_ax, master.frequency)):
            ax.plot(np.asarray(frequency)[rows], np.asarray(master.storage)[rows], "o",
                    ms=3.0, color=colour, gid="isotherm-storage")
            ax.plot(np.asarray(frequency)[rows], np.asarray(master.loss)[rows], "s",
                    ms=3.0, mfc="none", color=colour, gid="isotherm-loss")
    shifted_ax.plot(omega, modulus.real, "-", color="black", lw=1.0,
                    gid="master-storage-fit", label="$E'$ fit")
    shifted_ax.plot(omega, modulus.imag, "--", color="black", lw=1.0,
                    gid="master-loss-fit", label="$E''$ fit")
    for ax in (measured_ax, shifted_ax):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_ylabel(r"$E'$ (filled), $E''$ (open) (Pa)")
    measured_ax.set_xlabel(r"$\omega$ (rad/s)")
    measured_ax.set_title(f"(c) {temperatures.size} isotherms as measured")
    shifted_ax.set_xlabel(r"$\omega a_T$ (rad/s)")
    fitted = " (fitted)" if master.fitted else ""
    shifted_ax.set_title(
        rf"(d) shifted to $T_\mathrm{{ref}}$ = {master.T_ref:g}: WLF $C_1$ = "
        rf"{master.C1:.4g}, $C_2$ = {master.C2:.4g}{fitted}")
    shifted_ax.legend(loc="lower right")
    colour_bar = figure.colorbar(ScalarMappable(norm=norm, cmap=colour_map),
                                 ax=[measured_ax, shifted_ax], shrink=0.9)
    colour_bar.set_label("temperature $T$")
