"""The robustness atlas: each method's operating envelope, side by side with its baseline.

``impctl atlas METHOD`` reads the method's entry of ``methods.yaml`` (beside this file), runs one
sweep (:mod:`impctl.sweep`) per map and side (method, baseline) over the map's two axes × seeds,
and draws for each map two heat maps per side: the success rate (share of seeds whose run status
is ``ok``) and the median headline metric. Written: ``DIR/<map>.png`` and one page
``DIR/index.html`` (figures inlined, plus the numbers as tables). The sweeps live in
``DIR/sweeps/`` and resume like any sweep. The atlas is a user of the sweep, not a runner.
"""

from __future__ import annotations

import base64
import html
import json
import math
import textwrap
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from ..exceptions import ImpctlError
from ..trajectory import atomic_write_bytes, atomic_write_text


def methods() -> dict:
    text = resources.files(__package__).joinpath("methods.yaml").read_text(encoding="utf-8")
    return yaml.safe_load(text)


def method_entry(name: str) -> dict:
    table = methods()
    if name not in table:
        raise ImpctlError(f"unknown atlas method {name!r}; accepted: {', '.join(table)}")
    return table[name]


def _cell_stats(rows: list[dict], xkey, ykey, xs, ys, metric) -> tuple[np.ndarray, np.ndarray]:
    success = np.full((len(ys), len(xs)), np.nan)
    value = np.full((len(ys), len(xs)), np.nan)
    for iy, yv in enumerate(ys):
        for ix, xv in enumerate(xs):
            cell = [r for r in rows if _same(r.get(xkey), xv) and _same(r.get(ykey), yv)]
            if not cell:
                continue
            success[iy, ix] = np.mean([r.get("status") == "ok" for r in cell])
            raw = [r.get(metric) for r in cell]
            vals = [float(v) for v in raw if isinstance(v, (int, float)) and not isinstance(v, bool)
                    and math.isfinite(v)]
            if vals:
                value[iy, ix] = float(np.median(vals))
    return success, value


def _same(a, b) -> bool:
    """A table value equals an axis value (numbers to 1e-9; a list-valued key is JSON text in the
    table and compares element-wise)."""
    if isinstance(b, (list, tuple)):
        if isinstance(a, str):
            try:
                a = json.loads(a)
            except ValueError:
                return False
        return (isinstance(a, (list, tuple)) and len(a) == len(b)
                and all(_same(x, y) for x, y in zip(a, b, strict=True)))
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    except (TypeError, ValueError):
        return a == b


def _tick(v) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


def texts_outside(fig) -> list[str]:
    """The visible text artists of ``fig`` whose drawn extent leaves the figure (empty: none
    clipped). Draws the figure once (layout included)."""
    from matplotlib.text import Text

    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    box = fig.bbox
    out = []
    for t in fig.findobj(Text):
        if not t.get_visible() or not t.get_text().strip():
            continue
        e = t.get_window_extent(renderer)
        if e.x0 < box.x0 - 0.5 or e.y0 < box.y0 - 0.5 or e.x1 > box.x1 + 0.5 or e.y1 > box.y1 + 0.5:
            out.append(t.get_text())
    return out


def _fit_texts(fig, wrapped: list[tuple], max_rounds: int = 6) -> None:
    """Re-wrap titles and axis labels (``wrapped``: (text artist, full text, width in
    characters, the bounding box it must fit or None for the figure)) narrower until every one
    lies inside the figure and inside its own axes' column (a panel title wider than its panel
    would run into the neighbour or off the edge)."""
    renderer = fig.canvas.get_renderer()
    for _ in range(max_rounds):
        fig.draw(renderer)
        changed = False
        for i, (artist, full, width, limit_box) in enumerate(wrapped):
            e = artist.get_window_extent(renderer)
            box = limit_box() if limit_box is not None else fig.bbox
            vertical = artist.get_rotation() % 180 == 90
            too_long = e.height > box.height if vertical else e.width > box.width
            fb = fig.bbox
            outside = e.x0 < fb.x0 or e.x1 > fb.x1 or e.y0 < fb.y0 or e.y1 > fb.y1
            if (too_long or outside) and width > 12:
                width = max(12, int(width * 0.8))
                artist.set_text("\n".join(textwrap.fill(part, width) for part in full.split("\n")))
                wrapped[i] = (artist, full, width, limit_box)
                changed = True
        if not changed:
            return


def atlas_figure(title: str, mp: dict, panels: list[tuple[str, np.ndarray, np.ndarray]], metric_label: str):
    """The heat maps of one map: a column per side (success on top, headline below), every
    title and label wrapped to fit its panel and the figure (no clipped text: see texts_outside)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LogNorm, Normalize
    from matplotlib.figure import Figure

    xs, ys = mp["x"]["values"], mp["y"]["values"]
    fig = Figure(figsize=(4.6 * max(1, len(panels)), 7.6), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    axs = fig.subplots(2, max(1, len(panels)), squeeze=False)
    finite = np.concatenate([v[np.isfinite(v)].ravel() for _, _, v in panels]) if panels else np.array([])
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    log = finite.size and vmin > 0 and vmax / vmin > 30
    norm = LogNorm(vmin, vmax) if log else Normalize(vmin, vmax if vmax > vmin else vmin + 1)
    wrapped: list[tuple] = []
    for j, (label, success, value) in enumerate(panels):
        for i, (data, cmap, nrm, fmt, name) in enumerate((
                (success, "RdYlGn", Normalize(0, 1), "{:.0%}", "success (status ok)"),
                (value, "viridis_r", norm, "{:.3g}", metric_label + " (*: no seed ok)"))):
            ax = axs[i, j]
            im = ax.imshow(np.ma.masked_invalid(data), origin="lower", cmap=cmap, norm=nrm, aspect="auto")
            for iy in range(len(ys)):
                for ix in range(len(xs)):
                    d = data[iy, ix]
                    mark = "*" if i == 1 and success[iy, ix] == 0 else ""  # the value of failed runs
                    ax.text(ix, iy, "—" if not np.isfinite(d) else fmt.format(d) + mark, ha="center", va="center",
                            fontsize=9, color="black" if i == 0 or not np.isfinite(d) else "white")
            ax.set_xticks(range(len(xs)), [_tick(v) for v in mp["x"].get("ticks", xs)])
            ax.set_yticks(range(len(ys)), [_tick(v) for v in mp["y"].get("ticks", ys)])
            full_x, full_y = mp["x"]["label"], mp["y"]["label"]
            xl = ax.set_xlabel(textwrap.fill(full_x, 40))
            yl = ax.set_ylabel(textwrap.fill(full_y, 34))
            full_t = f"{label}\n{name}"
            tt = ax.set_title("\n".join(textwrap.fill(part, 48) for part in full_t.split("\n")), fontsize=9)
            col = ax.get_window_extent  # the panel's own width bounds its title and x label
            wrapped += [(tt, full_t, 48, col), (xl, full_x, 40, col), (yl, full_y, 34, col)]
            fig.colorbar(im, ax=ax, shrink=0.8)
    st = fig.suptitle(textwrap.fill(title, 90), fontsize=10)
    wrapped.append((st, title, 90, None))
    _fit_texts(fig, wrapped)
    return fig


def _draw(path: Path, title: str, mp: dict, panels: list[tuple[str, np.ndarray, np.ndarray]], metric_label: str):
    import io

    fig = atlas_figure(title, mp, panels, metric_label)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    atomic_write_bytes(path, buf.getvalue())
    return path


def _table_html(label: str, mp: dict, success: np.ndarray, value: np.ndarray) -> str:
    xs, ys = mp["x"]["values"], mp["y"]["values"]
    head = "".join(f"<th>{html.escape(_tick(x))}</th>" for x in mp["x"].get("ticks", xs))
    ys_shown = mp["y"].get("ticks", ys)
    body = ""
    for iy in reversed(range(len(ys))):
        cells = "".join(
            f"<td>{'—' if not np.isfinite(success[iy, ix]) else f'{success[iy, ix]:.0%}'}"
            f" / {'—' if not np.isfinite(value[iy, ix]) else f'{value[iy, ix]:.3g}'}</td>" for ix in range(len(xs)))
        body += f"<tr><th>{html.escape(_tick(ys_shown[iy]))}</th>{cells}</tr>"
    return (f"<table><caption>{html.escape(label)}: success / headline (rows: "
            f"{html.escape(mp['y']['label'])}, columns: {html.escape(mp['x']['label'])})</caption>"
            f"<tr><th></th>{head}</tr>{body}</table>")


def run_atlas(name: str, out_dir: Path, engine, *, seeds: int | None = None, make_progress=None,
              stream=None, entry: dict | None = None, figures_dir: Path | None = None) -> dict:
    """Run (or resume) the atlas of method ``name`` (or of the given ``entry``, same form as
    methods.yaml) into ``out_dir``; returns {map: {side: {"success", "headline"}}}. With
    ``figures_dir``, each map's PNG is also written there as ``<name>_map<N>.png`` (the README's
    figures in docs/atlas/)."""
    from ..sweep import make_spec, run_sweep

    entry = method_entry(name) if entry is None else entry
    out_dir = Path(out_dir)
    n_seeds = int(seeds or entry.get("seeds", 1))
    metric = entry["headline"]["metric"]
    sides = [("method", entry.get("label", name), entry["scenario"], entry.get("set", [])),
             ("baseline", entry["baseline"]["label"], entry["baseline"]["scenario"], entry["baseline"].get("set", []))]
    fixed_outputs = ["outputs.plots=false", "outputs.viewer=false", "outputs.trajectory=false"]
    result: dict = {}
    sections = []
    for m_i, mp in enumerate(entry["maps"]):
        xkey, ykey = mp["x"]["key"], mp["y"]["key"]
        map_name = f"map{m_i + 1}_{xkey.split('.')[-1]}_x_{ykey.split('.')[-1]}"
        panels = []
        tables = []
        for side, label, scenario, overrides in sides:
            grid = [f"{xkey}={','.join(json.dumps(v) for v in mp['x']['values'])}",
                    f"{ykey}={','.join(json.dumps(v) for v in mp['y']['values'])}"]
            spec = make_spec(grid, seeds=n_seeds, base_seed=0, fixed=[*fixed_outputs, *overrides])
            if stream is not None:
                stream.write(f"atlas {name}: {map_name}, {side} ({scenario})\n")
                stream.flush()
            res = run_sweep(scenario, spec, out_dir / "sweeps" / f"{map_name}_{side}", engine,
                            make_progress=make_progress)
            if res.interrupted:
                raise KeyboardInterrupt
            success, value = _cell_stats(res.rows, xkey, ykey, mp["x"]["values"], mp["y"]["values"], metric)
            panels.append((f"{side}: {label}", success, value))
            tables.append(_table_html(f"{side}: {label}", mp, success, value))
            result.setdefault(map_name, {})[side] = {"success": success.tolist(), "headline": value.tolist()}
        png = _draw(out_dir / f"{map_name}.png", entry["title"], mp, panels, entry["headline"]["label"])
        if figures_dir is not None:
            Path(figures_dir).mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(Path(figures_dir) / f"{name}_map{m_i + 1}.png", png.read_bytes())
        data = base64.b64encode(png.read_bytes()).decode()
        sections.append(f"<section><h2>{html.escape(mp['x']['label'])} × {html.escape(mp['y']['label'])}</h2>"
                        f"<img alt='{html.escape(map_name)}' src='data:image/png;base64,{data}'>"
                        + "".join(tables) + "</section>")
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>impctl atlas: {html.escape(name)}</title>"
            "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}img{max-width:100%}"
            "table{border-collapse:collapse;margin:8px 0}td,th{border:1px solid #aaa;padding:2px 8px}</style>"
            f"</head><body><h1>{html.escape(entry['title'])}</h1>"
            f"<p>Success: share of {n_seeds} seed(s) per cell whose run status is <code>ok</code> "
            "(impctl.outcome: no failure condition met, the learner's exit condition met). Headline: "
            f"{html.escape(entry['headline']['label'])} (<code>{html.escape(metric)}</code>, median over "
            "the seeds; marked * in the figures where no seed is ok: a failed run's figure, and a diverged "
            "run's covers only what it simulated). Baseline: " + html.escape(entry["baseline"]["label"]) + ".</p>"
            + "".join(sections) + "</body></html>\n")
    atomic_write_text(out_dir / "index.html", page)
    return result
