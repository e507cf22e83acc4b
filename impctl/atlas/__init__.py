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
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    except (TypeError, ValueError):
        return a == b


def _draw(path: Path, title: str, mp: dict, panels: list[tuple[str, np.ndarray, np.ndarray]], metric_label: str):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    xs, ys = mp["x"]["values"], mp["y"]["values"]
    fig = Figure(figsize=(4.2 * len(panels), 7.2), dpi=100, layout="constrained")
    axs = fig.subplots(2, len(panels), squeeze=False)
    finite = np.concatenate([v[np.isfinite(v)].ravel() for _, _, v in panels]) if panels else np.array([])
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    log = finite.size and vmin > 0 and vmax / vmin > 30
    from matplotlib.colors import LogNorm, Normalize

    norm = LogNorm(vmin, vmax) if log else Normalize(vmin, vmax if vmax > vmin else vmin + 1)
    for j, (label, success, value) in enumerate(panels):
        for i, (data, cmap, nrm, fmt, name) in enumerate((
                (success, "RdYlGn", Normalize(0, 1), "{:.0%}", "success (status ok)"),
                (value, "viridis_r", norm, "{:.3g}", metric_label))):
            ax = axs[i, j]
            im = ax.imshow(np.ma.masked_invalid(data), origin="lower", cmap=cmap, norm=nrm, aspect="auto")
            for iy in range(len(ys)):
                for ix in range(len(xs)):
                    d = data[iy, ix]
                    ax.text(ix, iy, "—" if not np.isfinite(d) else fmt.format(d), ha="center", va="center",
                            fontsize=9, color="black" if i == 0 else "white")
            ax.set_xticks(range(len(xs)), [f"{v:g}" if isinstance(v, (int, float)) else str(v) for v in xs])
            ax.set_yticks(range(len(ys)), [f"{v:g}" if isinstance(v, (int, float)) else str(v) for v in ys])
            ax.set_xlabel(mp["x"]["label"])
            ax.set_ylabel(mp["y"]["label"])
            ax.set_title(textwrap.fill(label, 52) + f"\n{name}", fontsize=9)
            fig.colorbar(im, ax=ax, shrink=0.8)
    fig.suptitle(title, fontsize=10)
    FigureCanvasAgg(fig)
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    atomic_write_bytes(path, buf.getvalue())
    return path


def _table_html(label: str, mp: dict, success: np.ndarray, value: np.ndarray) -> str:
    xs, ys = mp["x"]["values"], mp["y"]["values"]
    head = "".join(f"<th>{html.escape(str(x))}</th>" for x in xs)
    body = ""
    for iy in reversed(range(len(ys))):
        cells = "".join(
            f"<td>{'—' if not np.isfinite(success[iy, ix]) else f'{success[iy, ix]:.0%}'}"
            f" / {'—' if not np.isfinite(value[iy, ix]) else f'{value[iy, ix]:.3g}'}</td>" for ix in range(len(xs)))
        body += f"<tr><th>{html.escape(str(ys[iy]))}</th>{cells}</tr>"
    return (f"<table><caption>{html.escape(label)}: success / headline (rows: "
            f"{html.escape(mp['y']['label'])}, columns: {html.escape(mp['x']['label'])})</caption>"
            f"<tr><th></th>{head}</tr>{body}</table>")


def run_atlas(name: str, out_dir: Path, engine, *, seeds: int | None = None, make_progress=None,
              stream=None, entry: dict | None = None) -> dict:
    """Run (or resume) the atlas of method ``name`` (or of the given ``entry``, same form as
    methods.yaml) into ``out_dir``; returns {map: {side: {"success", "headline"}}}."""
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
            grid = [f"{xkey}={','.join(map(str, mp['x']['values']))}",
                    f"{ykey}={','.join(map(str, mp['y']['values']))}"]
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
            "the seeds). Baseline: " + html.escape(entry["baseline"]["label"]) + ".</p>"
            + "".join(sections) + "</body></html>\n")
    atomic_write_text(out_dir / "index.html", page)
    return result
