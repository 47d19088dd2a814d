"""Figures (flightsim/plots.py): every figure of every shipped case, rendered, keeps the rules.

The rules of issue 13, checked from the rendered Agg canvas in display coordinates: no two
texts overlap, no legend or annotation covers a line or sits on a filled area (a band, a bar)
of its axes, no text leaves the figure, every axis with tick labels has a name and a unit in
brackets, no offset or ``1e6`` multiplier, thousands separators from 1,000 up. SVG and PDF
files open: rendered by poppler's pdftoppm and parsed as SVG.
"""

from __future__ import annotations

import contextlib
import re
import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.path import Path as MplPath
from matplotlib.transforms import Bbox

import flightsim
from flightsim import plots
from tests.conftest import CONFIGS

SHIPPED = sorted(CONFIGS.glob("*.yaml"))


@pytest.fixture(scope="session")
def shipped_runs():
    """Every shipped case run once through the API (nothing written): file stem to Result."""
    return {}


def _result(shipped_runs, path):
    if path.stem not in shipped_runs:
        shipped_runs[path.stem] = flightsim.run(path)
    return shipped_runs[path.stem]


def _drawn(figure):
    FigureCanvasAgg(figure).draw()
    return figure.canvas.get_renderer()


def _tick_labels(axis):
    return [
        label
        for tick in axis._update_ticks()
        for label in (tick.label1, tick.label2)
        if label.get_visible() and label.get_text()
    ]


def _boxes(figure, renderer):
    """``(what, bbox)`` of every text of the figure; a legend counts as one box."""
    found = [(f"figure text {t.get_text()!r}", t.get_window_extent(renderer)) for t in figure.texts]
    for ax in _every_axes(figure):
        for t in (ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label, *ax.texts):
            if t.get_visible() and t.get_text():
                found.append((f"text {t.get_text()!r}", t.get_window_extent(renderer)))
        for axis in (ax.xaxis, ax.yaxis):
            found += [
                (f"tick label {t.get_text()!r}", t.get_window_extent(renderer)) for t in _tick_labels(axis)
            ]
        legend = ax.get_legend()
        if legend is not None:
            found.append(
                (f"legend {[t.get_text() for t in legend.get_texts()]}", legend.get_window_extent(renderer))
            )
    return found


def _every_axes(figure):
    """The figure's axes and their children (a secondary axis, an inset)."""
    return [*figure.axes, *(child for ax in figure.axes for child in ax.child_axes)]


def _overlap(a, b, slack=1.0):
    return min(a.x1, b.x1) - max(a.x0, b.x0) > slack and min(a.y1, b.y1) - max(a.y0, b.y0) > slack


def _covers_line(box, line):
    """Whether ``box`` (display coordinates, shrunk by a pixel) crosses ``line``'s drawn path
    where it is drawn: inside its axes (a curve leaving the axes is clipped there)."""
    xy = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    inner = Bbox.intersection(box.padded(-1.0), line.axes.bbox)
    if inner is None or not xy.size:
        return False
    if line.get_linestyle() in ("None", "none", " ", ""):
        return inner.count_contains(xy) > 0
    return MplPath(xy).intersects_bbox(inner, filled=False)


def _filled(ax):
    """``(what, path in display coordinates)`` of every filled area of ``ax``: its patches (an
    ``axvspan`` band, histogram bars, a rectangle) and filled polygons (``fill_between``)."""
    found = [
        (f"patch {p.get_label()!r}", p.get_path().transformed(p.get_transform()))
        for p in ax.patches
        if p.get_visible() and p.get_fill()
    ]
    for collection in ax.collections:
        if isinstance(collection, PolyCollection) and collection.get_visible():
            shown = collection.get_transform()
            found += [
                (f"band {collection.get_label()!r}", path.transformed(shown))
                for path in collection.get_paths()
            ]
    return found


def _covers_area(box, path, ax):
    """Whether ``box`` (shrunk by a pixel) lies on the filled ``path`` where it is drawn: in ``ax``."""
    inner = Bbox.intersection(box.padded(-1.0), ax.bbox)
    return inner is not None and path.intersects_bbox(inner, filled=True)


CASES = [p.stem for p in SHIPPED]


@pytest.mark.parametrize("stem", CASES)
def test_figures_of_every_shipped_case_keep_the_rules(shipped_runs, stem):
    result = _result(shipped_runs, CONFIGS / f"{stem}.yaml")
    problems = []
    for name, figure in result.figures().items():
        problems += [f"{stem}/{name}: {p}" for p in _problems(figure)]
    assert not problems, "\n".join(problems)


def _problems(figure):
    renderer = _drawn(figure)
    problems = []
    boxes = _boxes(figure, renderer)
    page = figure.bbox
    for what, box in boxes:
        if box.x0 < page.x0 - 1 or box.y0 < page.y0 - 1 or box.x1 > page.x1 + 1 or box.y1 > page.y1 + 1:
            problems.append(f"{what} leaves the figure")
    for i, (what, box) in enumerate(boxes):
        for other, other_box in boxes[i + 1 :]:
            if _overlap(box, other_box):
                problems.append(f"{what} overlaps {other}")
    for ax in _every_axes(figure):
        covering = [t for t in ax.texts if t.get_visible() and t.get_text()]
        labelled = [(f"annotation {t.get_text()!r}", t.get_window_extent(renderer)) for t in covering]
        if ax.get_legend() is not None:
            labelled.append(("legend", ax.get_legend().get_window_extent(renderer)))
        filled = _filled(ax)
        for what, box in labelled:
            for line in ax.lines:
                if line.get_visible() and _covers_line(box, line):
                    problems.append(f"{what} covers the line {line.get_label()!r}")
            for area, path in filled:
                if _covers_area(box, path, ax):
                    problems.append(f"{what} sits on the {area}")
        for axis in (ax.xaxis, ax.yaxis):
            ticks = _tick_labels(axis)
            if ticks and not re.search(r"\S \[[^\]]+\]$", axis.label.get_text()):
                problems.append(f"axis label {axis.label.get_text()!r} is not 'name [unit]'")
            if "_" in axis.label.get_text():
                problems.append(f"axis label {axis.label.get_text()!r} is a code name")
            if axis.get_offset_text().get_text():
                problems.append(f"offset text {axis.get_offset_text().get_text()!r}")
            for t in ticks:
                if re.match(r"\D*\d{4}", t.get_text()):  # four digits before any separator or point
                    problems.append(f"tick label {t.get_text()!r} has no thousands separator")
    return problems


def test_figures_show_only_what_the_case_moved(shipped_runs):
    longitudinal = _result(shipped_runs, CONFIGS / "b727_alpha.yaml").figures()
    assert sorted(longitudinal) == ["angles_rates_vs_time", "displacements_vs_time", "range_vs_altitude"]
    named = []
    for ax in longitudinal["angles_rates_vs_time"].axes:
        named.append(ax.get_ylabel())
        named += [t.get_text() for t in ax.get_legend().get_texts()] if ax.get_legend() else []
    assert "angle of attack α [rad]" in named and "pitch angle θ [rad]" in named
    assert not [n for n in named if "sideslip" in n or "roll rate" in n or "β" in n]
    lateral = _result(shipped_runs, CONFIGS / "b727_beta.yaml").figures()
    assert {"range_vs_lateral", "angles_rates_early"} <= set(lateral)
    early = lateral["angles_rates_early"].axes[0].lines[0].get_xdata()
    assert early[0] == 0.0 and early[-1] == 20.0
    track = lateral["range_vs_lateral"].axes[0]
    assert track.get_aspect() == 1.0
    assert any("heading at the end ψ = -0.46" in t.get_text() for t in track.get_legend().get_texts())


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (25000.0, "25,000"),
        (-492443.0, "\N{MINUS SIGN}492,443"),
        (9999.0, "9,999"),
        (5000.0, "5,000"),
        (999.0, "999"),
        (-1500.0, "\N{MINUS SIGN}1,500"),
        (1234567.5, "1,234,567.5"),
    ],
)
def test_thousands_separators_from_a_thousand_as_the_text_writes_them(value, text):
    """As the answers write numbers (``2,000 ft``), so that one axis does not read 5000 then 10,000."""
    formatter = plots.Thousands()
    formatter.set_locs([value - 1, value, value + 1])
    assert formatter(value) == text
    assert formatter.get_offset() == ""


def test_a_rendering_names_its_files_and_refuses_what_it_cannot_write():
    assert plots.Rendering("svg").file_name("trajectory.png") == "trajectory.svg"
    with pytest.raises(ValueError, match="png, svg, pdf"):
        plots.Rendering("jpg")
    with pytest.raises(ValueError, match="between 20 and 1200"):
        plots.Rendering(dpi=5)
    for dpi in ("high", None, True):
        with pytest.raises(TypeError) as refused:
            plots.Rendering(dpi=dpi)
        assert str(refused.value) == f"dpi must be a number of dots per inch, 20 to 1200; got {dpi!r}"
    assert plots.Rendering(dpi=np.int64(150)).dpi == 150
    with pytest.raises(TypeError, match="title must be a string, got 5"):
        plots.Rendering(title=5)
    assert plots.Rendering(title="costs $5, not $\\alpha$").title  # math text that draws
    assert plots.Rendering(title="a $ sign").title  # one $ is no math text


@pytest.mark.parametrize(
    ("title", "detail"),
    [("$\\notacommand$", "Unknown symbol: \\notacommand, found '\\'"), ("$x^$", "found end of text")],
)
def test_a_title_whose_math_text_cannot_be_drawn_is_refused_before_the_run(cli, tmp_path, title, detail):
    result = cli("glider", "--title", title, "--out", "o")
    assert result.exit_code == 2
    assert result.stderr.endswith(
        f"Error: Invalid value for '--title': the title {title} holds math text matplotlib cannot draw "
        f"({detail}); write \\$ for a dollar sign\n"
    )
    assert not (tmp_path / "o").exists()


def test_title_replaces_every_figures_title():
    result = flightsim.glider()
    for figure in result.figures(title="Jane Doe, homework 3").values():
        shown = figure._suptitle.get_text() if figure._suptitle else figure.axes[0].get_title()
        assert shown == "Jane Doe, homework 3"


def _pdf_opens(data: bytes) -> bool:
    """A pure-Python check: the header, the end marker, and ``startxref`` pointing at the xref table."""
    if not data.startswith(b"%PDF-1.") or not data.rstrip().endswith(b"%%EOF"):
        return False
    offset = int(data[data.rindex(b"startxref") + len(b"startxref") :].split()[0])
    return data[offset : offset + 4] == b"xref"


@pytest.mark.parametrize("fmt", ["svg", "pdf"])
def test_format_writes_figures_that_open(cli, tmp_path, fmt):
    result = cli("glider", "--format", fmt, "--dpi", "150", "--title", "Jane Doe")
    assert result.exit_code == 0, result.output
    folder = tmp_path / "out" / "glider"
    names = sorted(p.name for p in folder.iterdir())
    assert names == sorted(
        ["timeseries.csv", f"altitude_range_vs_time.{fmt}", f"trajectory.{fmt}", "summary.json"]
    )
    for figure in folder.glob(f"*.{fmt}"):
        data = figure.read_bytes()
        if fmt == "svg":
            assert ElementTree.fromstring(data).tag.endswith("svg")
        else:
            assert _pdf_opens(data), figure


def _inked(rgb: np.ndarray) -> float:
    """The share of pixels a figure draws on: not white (nor transparent), of an RGB(A) image in [0, 1]."""
    drawn = np.min(rgb[..., :3], axis=2) < 0.98
    if rgb.shape[-1] == 4:
        drawn &= rgb[..., 3] > 0
    return float(np.mean(drawn))


def _pdf_rendered(path, tmp_path) -> tuple[int, tuple[int, int], float] | None:
    """``(pages, (width, height) in pixels at 72 dpi, inked share)`` of a PDF as poppler renders
    it (``pdfinfo``, ``pdftoppm``: Debian's poppler-utils, which ``.ci/run`` installs); None if
    poppler cannot read it."""
    import shutil
    import subprocess

    from matplotlib.image import imread

    if not (shutil.which("pdftoppm") and shutil.which("pdfinfo")):
        pytest.fail("no pdftoppm/pdfinfo on PATH: apt-get install poppler-utils (.ci/run does)")
    info = subprocess.run(["pdfinfo", str(path)], capture_output=True, text=True)
    stem = tmp_path / f"{path.stem}-poppler"
    drawn = subprocess.run(
        ["pdftoppm", "-r", "72", "-png", "-singlefile", str(path), str(stem)], capture_output=True
    )
    if info.returncode or drawn.returncode:
        return None
    pages = int(re.search(r"^Pages:\s+(\d+)", info.stdout, re.M).group(1))
    image = imread(stem.with_suffix(".png"))
    return pages, (image.shape[1], image.shape[0]), _inked(image)


SVG_DRAWN = """new Promise(done => {
  const img = document.getElementById('figure');
  const go = () => {
    if (!img.naturalWidth) return done(null);
    const canvas = document.createElement('canvas');
    canvas.width = img.naturalWidth;
    canvas.height = img.naturalHeight;
    const pen = canvas.getContext('2d');
    pen.drawImage(img, 0, 0);
    const d = pen.getImageData(0, 0, canvas.width, canvas.height).data;
    let inked = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (d[i + 3] > 0 && Math.min(d[i], d[i + 1], d[i + 2]) < 250) inked++;
    }
    done([canvas.width, canvas.height, inked / (canvas.width * canvas.height)]);
  };
  if (img.complete) go(); else { img.onload = go; img.onerror = () => done(null); }
})"""
"""An SVG drawn by Chromium as an image, then onto a canvas: ``[width, height, inked share]``,
or null if it does not load. (A data URL, so that the canvas may be read back.)"""


def _svg_rendered(browser, data: bytes, tmp_path) -> tuple[int, int, float] | None:
    import base64

    page = tmp_path / "svg.html"
    page.write_text(f'<img id="figure" src="data:image/svg+xml;base64,{base64.b64encode(data).decode()}">')
    drawn = browser.evaluate(page.resolve().as_uri(), SVG_DRAWN)
    return None if drawn is None else (int(drawn[0]), int(drawn[1]), float(drawn[2]))


@pytest.mark.parametrize(("fmt", "dpi"), [("pdf", 72), ("svg", 96)])
def test_svg_and_pdf_figures_render_as_their_png(cli, tmp_path, fmt, dpi):
    """Each vector figure, rendered by a real reader (poppler for PDF at 72 dpi, Chromium for SVG
    at its 96 px an inch), has one page of the PNG's size at that dpi and draws as much ink; a
    truncated file does not render."""
    from matplotlib.image import imread

    assert cli("glider", "--format", fmt, "--out", fmt).exit_code == 0
    assert cli("glider", "--dpi", str(dpi), "--out", "png").exit_code == 0
    from tests.reports.chromium import Browser

    with Browser() if fmt == "svg" else contextlib.nullcontext() as browser:
        for png in sorted((tmp_path / "png").glob("*.png")):
            expected = imread(png)
            figure = tmp_path / fmt / png.with_suffix(f".{fmt}").name
            data = figure.read_bytes()
            if fmt == "pdf":
                pages, size, inked = _pdf_rendered(figure, tmp_path)
                broken = tmp_path / "broken.pdf"
                broken.write_bytes(data[: len(data) // 2])
                assert pages == 1 and _pdf_rendered(broken, tmp_path) is None
            else:
                *size, inked = _svg_rendered(browser, data, tmp_path)
                assert _svg_rendered(browser, data[: len(data) // 2], tmp_path) is None
            assert abs(size[0] - expected.shape[1]) <= 1 and abs(size[1] - expected.shape[0]) <= 1, figure
            assert 0.02 < inked == pytest.approx(_inked(expected), rel=0.15), figure


def test_dpi_sets_the_size_of_a_png(cli, tmp_path):
    import struct

    sizes = []
    for dpi in ("55", "110"):
        assert cli("glider", "--dpi", dpi, "--out", dpi).exit_code == 0
        header = (tmp_path / dpi / "trajectory.png").read_bytes()[16:24]
        sizes.append(struct.unpack(">II", header))
    assert sizes[1] == (2 * sizes[0][0], 2 * sizes[0][1])


def test_run_takes_the_figure_options(cli, tmp_path):
    result = cli("run", CONFIGS / "glider.yaml", "--format", "pdf")
    assert result.exit_code == 0, result.output
    assert {p.suffix for p in (tmp_path / "out" / "glider").iterdir()} == {".csv", ".json", ".pdf"}


def test_api_save_takes_format_dpi_and_title(tmp_path):
    files = flightsim.glider().save(tmp_path, format="svg", dpi=90, title="Jane Doe")
    assert sorted(p.name for p in files) == sorted(
        ["timeseries.csv", "altitude_range_vs_time.svg", "trajectory.svg", "summary.json"]
    )
    with pytest.raises(ValueError, match="png, svg, pdf"):
        flightsim.glider().save(tmp_path / "x", format="gif")
    assert not (tmp_path / "x").exists()


def test_the_rules_catch_what_they_forbid():
    """The checker itself: a figure breaking each rule is reported, one rule at a time."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(4.0, 3.0))
    ax = figure.subplots()
    ax.plot([0.0, 1.0], [25_000.0, 1_000_000.0], label="a line under its legend")
    ax.legend(loc="center")
    ax.set_xlabel("theta_rad")
    ax.text(0.5, 0.5, "text on the legend", transform=ax.transAxes)
    problems = "\n".join(_problems(figure))
    assert "text 'text on the legend' overlaps legend ['a line under its legend']" in problems
    assert "legend covers the line 'a line under its legend'" in problems
    assert "axis label 'theta_rad' is not 'name [unit]'" in problems
    assert "axis label '' is not 'name [unit]'" in problems
    assert "has no thousands separator" in problems or "offset text" in problems
    assert not _problems(plots.tidy(flightsim.glider().figures()["trajectory"]))


def test_the_rules_catch_text_on_a_band_or_a_filled_area():
    """A label on an ``axvspan`` band, a legend on a ``fill_between`` area, a note on a bar."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(6.0, 4.0))
    band, area = figure.subplots(2, 1)
    band.axvspan(0.4, 0.6, color="C1", alpha=0.2, label="the band")
    band.text(0.5, 0.5, "on the band", ha="center", transform=band.transAxes)
    band.bar([0.1], [1.0], width=0.1, label="a bar")
    band.text(0.1, 0.5, "on the bar", ha="center")
    band.set_xlim(0.0, 1.0)
    area.fill_between([0.0, 1.0], [0.0, 0.0], [1.0, 1.0], color="C2", label="the area")
    area.legend(loc="center")
    area.set_xlim(-1.0, 2.0)
    problems = "\n".join(_problems(figure))
    assert "annotation 'on the band' sits on the patch 'the band'" in problems
    assert "annotation 'on the bar' sits on the patch" in problems
    assert "legend sits on the band 'the area'" in problems
    band.texts[0].set_x(0.8)  # moved off the band: no longer reported
    assert "'on the band' sits" not in "\n".join(_problems(figure))


def test_the_cl_sweep_zooms_on_the_optimum_where_the_two_best_cls_are_told_apart(shipped_runs):
    result = _result(shipped_runs, CONFIGS / "glider_cl_sweep.yaml")
    figure = result.figures()["range_vs_cl"]
    _drawn(figure)
    whole, zoom = figure.axes
    best, analytic = result.results["best_cl"], result.results["analytic_best_cl"]
    apart = {
        ax: abs(ax.transData.transform((best, 0))[0] - ax.transData.transform((analytic, 0))[0])
        for ax in (whole, zoom)
    }
    assert (
        apart[whole] < 10.0 < 50.0 < apart[zoom]
    )  # a pixel row of the page cannot tell them apart; the zoom can
    low, high = zoom.get_xlim()
    assert low < min(best, analytic) and max(best, analytic) < high and high - low < 0.2
    named = {t.get_text() for t in zoom.texts}
    assert named == {f"best CL = {best:.4f}", f"CL* = {analytic:.4f}"}


SWEPT = ["glider_height_cl_grid", "glider_monte_carlo", "b727_beta_dispersion"]


@pytest.mark.parametrize("stem", SWEPT)
def test_results_on_the_axes_are_named_in_words_with_their_symbol(shipped_runs, stem):
    """Each result a sweep or dispersion plots is named by its model's table (a State), not
    spelt out from its column name (``x_touchdown_ft`` read as ``x touchdown [ft]``)."""
    result = _result(shipped_runs, CONFIGS / f"{stem}.yaml")
    states = plots._states(result.case)
    shown = list(result.study.data.shown)
    numeric = [r for r in shown if result.study.data.columns[r].dtype != bool]
    for name in shown:
        assert plots.label(name, states) != plots.label(name), f"{name} is named from its column"
    (figure,) = result.figures().values()
    labels = {a.get_xlabel() for a in figure.axes} | {a.get_ylabel() for a in figure.axes}
    assert {plots.label(n, states) for n in numeric} <= labels


def test_the_gliders_results_read_as_a_textbook_names_them(shipped_runs):
    states = plots._states(_result(shipped_runs, CONFIGS / "glider_monte_carlo.yaml").case)
    assert plots.label("x_touchdown_ft", states) == "touchdown range x [ft]"
    assert plots.label("t_touchdown_s", states) == "time of touchdown t [s]"
    figure = _result(shipped_runs, CONFIGS / "glider_monte_carlo.yaml").figures()["dispersion"]
    assert "P(reaches the land) = 1.000 (2,000 of 2,000)" in figure._suptitle.get_text()
    ranges = _result(shipped_runs, CONFIGS / "glider_monte_carlo.yaml").study.data.columns["x_touchdown_ft"]
    legend = [t.get_text() for t in figure.axes[0].get_legend().get_texts()]
    marks = [t for t in legend if t.startswith("p")]
    assert [t.split(" = ")[0] for t in marks] == ["p5", "p50", "p95"]
    assert all(t.endswith(" ft") for t in marks)  # the percentiles with their unit
    p50 = float(marks[1].split(" = ")[1].removesuffix(" ft").replace(",", ""))
    assert p50 == pytest.approx(np.percentile(ranges, 50), abs=0.5)  # whole feet: a spread of 2,000 ft
    assert {len(t.split(" = ")[1].partition(".")[2].removesuffix(" ft")) for t in marks} == {0}


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        ([481.794, 513.806, 543.85], ["481.8", "513.8", "543.9"]),  # a spread of 62: tenths
        ([23677.5, 24700.2, 25726.4], ["23,678", "24,700", "25,726"]),
        ([0.0012, 0.00155, 0.0019], ["0.001200", "0.001550", "0.001900"]),  # a spread of 7e-4
        ([7.0, 7.0, 7.0], ["7", "7", "7"]),  # no spread: six significant digits
    ],
)
def test_the_percentiles_of_a_histogram_share_their_decimals(values, expected):
    assert plots._alike(np.array(values)) == expected


def test_distances_of_hundreds_of_thousands_of_feet_are_read_in_nautical_miles_too(shipped_runs):
    def nmi(figure):
        return sorted(
            child.get_ylabel() or child.get_xlabel()
            for ax in figure.axes
            for child in ax.child_axes
            if "[nmi]" in (child.get_ylabel() + child.get_xlabel())
        )

    long = _result(shipped_runs, CONFIGS / "b727_beta.yaml").figures()
    assert nmi(long["displacements_vs_time"]) == ["lateral displacement y [nmi]", "range x [nmi]"]
    assert nmi(long["range_vs_altitude"]) == ["range x [nmi]"]
    _drawn(long["displacements_vs_time"])  # a secondary axis takes its limits when drawn
    (axes,) = long["displacements_vs_time"].axes[:1]
    (right,) = axes.child_axes
    feet = axes.get_ylim()[1]
    assert right.get_ylim()[1] == pytest.approx(feet * 0.3048 / 1852.0, rel=1e-12)
    short = _result(shipped_runs, CONFIGS / "b727_alpha.yaml").figures()
    assert nmi(short["displacements_vs_time"]) == [] == nmi(short["range_vs_altitude"])


def test_b727_titles_name_the_sources_case_and_what_it_moved_in_symbols(shipped_runs):
    for stem, moved in (
        ("b727_alpha", "case (a), from trim, α0 = 0.1 rad"),
        ("b727_beta", "case (b), from trim, β0"),
    ):
        for name, figure in _result(shipped_runs, CONFIGS / f"{stem}.yaml").figures().items():
            title = figure._suptitle.get_text()
            assert title.startswith(f"Boeing 727, {moved}"), (name, title)
            assert "_" not in title and "b727" not in title
    doublet = _result(shipped_runs, CONFIGS / "b727_elevator_doublet.yaml").figures()
    assert (
        doublet["angles_rates_vs_time"]
        ._suptitle.get_text()
        .startswith("Boeing 727 from trim, elevator doublet")
    )
