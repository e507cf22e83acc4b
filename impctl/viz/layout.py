"""Where the axes of impctl's figures go: a grid layout measured from what each axes shows.

:class:`GridLayout` is a matplotlib layout engine for the figures of :mod:`impctl.viz.plots`: a
grid of axes (``Figure.subplots``), optionally a colorbar beside the whole grid, a suptitle above
it and a figure legend below it (``loc="outside lower center"``). It gives each grid column the
room its widest y tick labels and y label need, each row the room of its titles, x tick labels and
x labels, and the figure the room of the suptitle, the legend and the colorbar, like matplotlib's
constrained layout. It measures only the text it places: the tick labels come from each axis's
locator and formatter (the strings the draw will show, in the view limits) and are measured with
the renderer's cached text metrics. Constrained layout instead asks every axes for its tight
bounding box, which updates every tick of every axes, twice per layout; on
``metrics_per_trial.png`` (13 panels) that was about 30 % of the figure's drawing.

Two passes: the number of ticks a locator gives depends on the axes' size, which the first pass
sets. What is not measured (tick marks, spines) is covered by the paddings.
"""

from __future__ import annotations

import numpy as np
from matplotlib import cbook, rcParams
from matplotlib.font_manager import FontProperties
from matplotlib.layout_engine import LayoutEngine

PAD_PT = 3.0  # space between the grid's cells and around the figure's edge (constrained layout's)
_OFFSET_TEXT_PAD_PT = 3.0  # matplotlib's Axis.OFFSETTEXTPAD


def _rc(key: str):
    return rcParams[key]  # type: ignore[index]  # (typed with literal keys only)


class GridLayout(LayoutEngine):
    """Lay out a figure's grid of axes (see the module docstring) at every draw.

    ``colorbar``: set by the figure's code to ``(cax, shrink, aspect)`` for a colorbar beside
    the whole grid: its height is ``shrink`` of the grid's, its width ``1/aspect`` of its height.
    """

    _adjust_compatible = False
    _colorbar_gridspec = False

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.colorbar = None

    def execute(self, fig) -> None:
        renderer = fig._get_renderer()  # as matplotlib's own engines do
        for _ in range(2):
            _lay_out(fig, renderer, self.colorbar)


def _tick_text(axis, which: str) -> tuple[list[str], str]:
    """The tick label strings the draw will show on ``axis`` (``which``: major or minor), and the
    major formatter's offset text (a "1e-5" multiplier, "" when none)."""
    if which == "major":
        locs, formatter = np.asarray(axis.get_majorticklocs(), dtype=float), axis.get_major_formatter()
    else:
        locs, formatter = np.asarray(axis.get_minorticklocs(), dtype=float), axis.get_minor_formatter()
    if not len(locs):
        return [], ""
    labels = formatter.format_ticks(locs)
    offset = formatter.get_offset() if which == "major" else ""
    lo, hi = sorted(axis.get_view_interval())
    transform = axis.get_transform()
    with np.errstate(all="ignore"):
        lo_t, hi_t = transform.transform(np.array([lo, hi]))
        locs_t = transform.transform(locs)
    tol = 1e-10 * abs(hi_t - lo_t)  # matplotlib's _interval_contains_close
    shown = [s for s, t in zip(labels, locs_t) if s and lo_t - tol <= t <= hi_t + tol]
    return shown, offset


def _text_size(renderer, text: str, prop) -> tuple[float, float]:
    """(width, height) in pixels of a one-line text as matplotlib lays it out."""
    ismath = "TeX" if rcParams["text.usetex"] else cbook.is_math_text(text)
    w, h, d = renderer.get_text_width_height_descent(text, prop, ismath=ismath)
    _, h_lp, d_lp = renderer.get_text_width_height_descent("lp", prop, ismath=False)
    return w, max(h - d, h_lp - d_lp) + max(d, d_lp)


def _tick_labels_size(axis, renderer, side: str) -> tuple[float, float, str]:
    """Widest and tallest tick label (px) on ``side`` of ``axis`` (0 when its labels are off there),
    and the offset text."""
    params = axis.get_tick_params(which="major")
    if not params.get(f"label{side}", side in ("bottom", "left")):
        return 0.0, 0.0, ""
    prop = FontProperties(size=params.get("labelsize", _rc(f"{axis.axis_name}tick.labelsize")))
    major, offset = _tick_text(axis, "major")
    minor, _ = _tick_text(axis, "minor")
    sizes = [_text_size(renderer, s, prop) for s in {*major, *minor}]
    if not sizes:
        return 0.0, 0.0, offset
    return max(w for w, _ in sizes), max(h for _, h in sizes), offset


def _tick_room_pt(axis) -> float:
    """Points between the axes' edge and its tick labels: tick length (outward) and pad."""
    params = axis.get_tick_params(which="major")
    name = axis.axis_name
    size = params.get("length", _rc(f"{name}tick.major.size"))
    pad = params.get("pad", _rc(f"{name}tick.major.pad"))
    direction = params.get("direction", _rc(f"{name}tick.direction"))
    return pad + (size if direction == "out" else size / 2 if direction == "inout" else 0.0)


def _label_extent(label, renderer, horizontal: bool) -> float:
    if not label.get_visible() or not label.get_text():
        return 0.0
    box = label.get_window_extent(renderer)
    return box.width if horizontal else box.height


def _decorations(ax, renderer) -> dict[str, float]:
    """Room (px) that ``ax`` needs outside its frame on each side."""
    px = ax.figure.dpi / 72.0
    room = {"left": 0.0, "right": 0.0, "bottom": 0.0, "top": 0.0}
    y, x = ax.yaxis, ax.xaxis
    y_pos = y.get_label_position()
    for side in ("left", "right"):
        w, _, _ = _tick_labels_size(y, renderer, side)
        need = (_tick_room_pt(y) * px + w) if w else 4 * px  # at most the tick marks
        if y_pos == side and y.label.get_text():
            need += y.labelpad * px + _label_extent(y.label, renderer, horizontal=True)
        room[side] = need
    x_pos = x.get_label_position()
    x_offset = ""
    for side in ("bottom", "top"):
        w, h, off = _tick_labels_size(x, renderer, side)
        x_offset = x_offset or off
        need = (_tick_room_pt(x) * px + h) if h else 4 * px
        if x_pos == side and x.label.get_text():
            need += x.labelpad * px + _label_extent(x.label, renderer, horizontal=False)
        room[side] = max(room[side], need)
        if w:  # the first and last labels are centred on their ticks: half of them may stick out
            room["left"] = max(room["left"], w / 2)
            room["right"] = max(room["right"], w / 2)
    if x_offset:
        prop = x.offsetText.get_fontproperties()
        room["bottom"] += _OFFSET_TEXT_PAD_PT * px + _text_size(renderer, x_offset, prop)[1]
    _, _, y_offset = _tick_labels_size(y, renderer, "left" if y_pos == "left" else "right")
    title_h = max(_label_extent(t, renderer, horizontal=False) for t in (ax.title, ax._left_title, ax._right_title))
    offset_h = (_OFFSET_TEXT_PAD_PT * px + _text_size(renderer, y_offset, y.offsetText.get_fontproperties())[1]
                if y_offset else 0.0)
    title_pad = rcParams["axes.titlepad"] * px
    # a title that would overlap the offset text is moved above it (Axes._update_title_position)
    room["top"] = max(room["top"], (title_h + max(title_pad, offset_h)) if title_h else offset_h)
    return room


def _lay_out(fig, renderer, colorbar) -> None:
    width, height = fig.bbox.width, fig.bbox.height  # px
    px = fig.dpi / 72.0
    pad = PAD_PT * px
    cax = colorbar[0] if colorbar else None
    grid = [ax for ax in fig.axes if ax is not cax and ax.get_subplotspec() is not None]
    if not grid:
        return
    nrows, ncols = grid[0].get_subplotspec().get_gridspec().get_geometry()
    left, right = np.zeros(ncols), np.zeros(ncols)
    top, bottom = np.zeros(nrows), np.zeros(nrows)
    for ax in grid:
        if not ax.get_visible():
            continue
        spec = ax.get_subplotspec()
        room = _decorations(ax, renderer)
        left[spec.colspan.start] = max(left[spec.colspan.start], room["left"])
        right[spec.colspan.stop - 1] = max(right[spec.colspan.stop - 1], room["right"])
        top[spec.rowspan.start] = max(top[spec.rowspan.start], room["top"])
        bottom[spec.rowspan.stop - 1] = max(bottom[spec.rowspan.stop - 1], room["bottom"])

    fig_top = pad
    suptitle = fig._suptitle
    if suptitle is not None and suptitle.get_visible() and suptitle.get_text():
        if getattr(suptitle, "_autopos", True):
            suptitle.set_y(1.0 - pad / height)  # its top edge (va="top") one pad below the figure's
        fig_top += suptitle.get_window_extent(renderer).height + pad
    fig_bottom = pad
    for legend in fig.legends:
        if getattr(legend, "_outside_loc", None) == "lower":
            gap = legend.borderaxespad * legend.prop.get_size_in_points() * px  # the legend's own from the edge
            fig_bottom += legend.get_window_extent(renderer).height + gap + pad
    cbar_room = 0.0
    if cax is not None:
        _, shrink, aspect = colorbar
        cb_deco = _decorations(cax, renderer)
    # the grid's cells: equal widths and heights, with each column's and row's decorations
    cell_h = (height - fig_top - fig_bottom - top.sum() - bottom.sum() - (nrows - 1) * pad) / nrows
    cell_h = max(cell_h, 10.0 * px)
    if cax is not None:
        block_h = nrows * cell_h + (nrows - 1) * pad + top[1:].sum() + bottom[:-1].sum()
        cb_h = shrink * block_h
        cb_w = cb_h / aspect
        cbar_room = 2 * pad + cb_w + cb_deco["right"]
    cell_w = (width - 2 * pad - left.sum() - right.sum() - (ncols - 1) * 2 * pad - cbar_room) / ncols
    cell_w = max(cell_w, 10.0 * px)
    x0 = pad + np.cumsum(np.concatenate([[0.0], (left + cell_w + right + 2 * pad)[:-1]])) + left
    y_top = height - fig_top - np.cumsum(np.concatenate([[0.0], (top + cell_h + bottom + pad)[:-1]])) - top
    for ax in grid:
        spec = ax.get_subplotspec()
        c0, c1 = spec.colspan.start, spec.colspan.stop - 1
        r0, r1 = spec.rowspan.start, spec.rowspan.stop - 1
        x_left = x0[c0]
        x_right = x0[c1] + cell_w
        y_hi = y_top[r0]
        y_lo = y_top[r1] - cell_h
        ax.set_position([x_left / width, y_lo / height, (x_right - x_left) / width, (y_hi - y_lo) / height])
    if cax is not None:
        block_top, block_bottom = y_top[0], y_top[-1] - cell_h
        mid = 0.5 * (block_top + block_bottom)
        cb_x = x0[-1] + cell_w + right[-1] + 2 * pad
        cax.set_position([cb_x / width, (mid - cb_h / 2) / height, cb_w / width, cb_h / height])
