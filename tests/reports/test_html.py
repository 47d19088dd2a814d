"""`DIR/report.html`: every case and check, each figure as a thumbnail — checked in a real browser."""

from __future__ import annotations

import re

import pytest

from tests.reports.chromium import Browser

PAGE = """(() => {
  const text = row => Array.from(row.cells, c => c.textContent);
  const cells = selector => Array.from(document.querySelectorAll(selector), text);
  return JSON.stringify({
    rows: cells('#cases tbody tr'),
    checks: cells('table.checks tbody tr'),
    answers: Array.from(document.querySelectorAll('p.answer'), p => p.textContent),
    images: Array.from(document.images, i => ({
      src: i.getAttribute('src'),
      loaded: i.complete && i.naturalWidth > 0,
      link: i.closest('a') && i.closest('a').getAttribute('href'),
    })),
  });
})()"""


@pytest.fixture(scope="module")
def browser():
    with Browser() as b:
        yield b


def read_page(browser, out):
    import json

    return json.loads(browser.evaluate((out / "report.html").resolve().as_uri(), PAGE))


def test_every_row_check_answer_and_image_is_there_and_loads(cli, tmp_path, browser):
    (tmp_path / "fine.yaml").write_text("model: glider\nexpect:\n  reaches_land: true\n")
    (tmp_path / "seed.yaml").write_text(
        "model: glider\nexpect:\n"
        "  t_touchdown_s: {value: 515.549, tol: 0.1}\n"
        "  x_touchdown_ft: {min: 20000}\n"
    )
    result = cli("run", "fine.yaml", "seed.yaml")
    assert result.exit_code == 1
    page = read_page(browser, tmp_path / "out")
    assert [row[:3] for row in page["rows"]] == [["fine", "glider", "PASS"], ["seed", "glider", "FAIL"]]
    assert [row[3] for row in page["rows"]] == ["1/1", "1/2"]
    assert page["checks"][1] == [
        "t_touchdown_s",
        "514.4446394",
        "515.549",
        "",
        "",
        "0.1",
        "1.004360563",
        "FAIL",
    ]
    assert page["checks"][2][0] == "x_touchdown_ft" and page["checks"][2][3] == "20000"
    assert page["answers"] == ["CL 0.9: reaches land, touchdown 514.445 s at 24,740.2 ft"] * 2
    pngs = sorted(
        f"{case}/{p.name}" for case in ("fine", "seed") for p in (tmp_path / "out" / case).glob("*.png")
    )
    assert len(pngs) == 4
    assert sorted(i["src"] for i in page["images"]) == pngs
    assert all(i["loaded"] and i["link"] == i["src"] for i in page["images"]), page["images"]


def test_a_missing_figure_is_seen_as_not_loading(cli, tmp_path, browser):
    """The browser check can fail: remove a PNG and its thumbnail no longer loads."""
    (tmp_path / "fine.yaml").write_text("model: glider\n")
    assert cli("run", "fine.yaml").exit_code == 0
    gone = next((tmp_path / "out" / "fine").glob("*.png"))
    gone.unlink()
    images = read_page(browser, tmp_path / "out")["images"]
    assert [i["src"] for i in images if not i["loaded"]] == [f"fine/{gone.name}"]


def test_the_page_needs_no_network(cli, tmp_path):
    (tmp_path / "fine.yaml").write_text("model: glider\n")
    cli("run", "fine.yaml", "--no-plots")
    text = (tmp_path / "out" / "report.html").read_text()
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", text) and "<script" not in text
    assert "@import" not in text and "url(" not in text
