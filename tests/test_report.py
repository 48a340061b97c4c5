"""Tests of twoinertia.report: the HTML page (parsed, and rendered by headless Chromium)
and the strict-JSON metrics file."""

from __future__ import annotations

import base64
import json
import math
import os
import shutil
import struct
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from twoinertia.params import ParameterError  # noqa: E402
from twoinertia.report import render_html, write_metrics_json  # noqa: E402

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
EVIL = "<script>alert('x')</script> & \"quotes\""
CHROMIUM_TIMEOUT_S = 30  # generous upper bound; a run takes ~1-2 s here
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
# Appended to a copy of the page in the browser test only (the report itself has no
# script): records how many images decoded to a non-zero natural width.
IMAGE_CHECK_SCRIPT = (
    "<script>window.addEventListener('load', function () {"
    " var im = document.images, ok = 0;"
    " for (var k = 0; k < im.length; k++) { if (im[k].complete && im[k].naturalWidth > 0) ok++; }"
    " document.body.dataset.imagesOk = ok + '/' + im.length; });</script>"
)


def _png(path: Path, color: str) -> Path:
    fig, ax = plt.subplots(figsize=(3, 2), dpi=50)
    t = np.linspace(0.0, 1.0, 50)
    ax.plot(t, np.sin(2 * np.pi * t), color=color)
    fig.savefig(path, format="png")
    plt.close(fig)
    return path


def _png_size(data: bytes) -> tuple[int, int]:
    assert data.startswith(PNG_SIGNATURE)
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.fixture
def page(tmp_path: Path) -> Path:
    figs = [
        ("Sinusoidal joint torque, no compensation", _png(tmp_path / "a.png", "red"), "fig9a"),
        ("Step response " + EVIL, _png(tmp_path / "b.png", "blue"), "fig8"),
    ]
    out = tmp_path / "report.html"
    render_html(
        out,
        title="twoinertia reproduction <test>",
        params={
            "J_M": (1.05e-3, "kg m^2"),
            "K": {"value": 1.2e3, "unit": "N m/rad"},
            "eps": 6e-3,
        },
        design={"K_p": np.float64(12.5), "omega_RFOB": (2 * math.pi * 50, "rad/s")},
        cases={
            "fig8_no_servo": {"rise_time_s": 0.0123, "overshoot_pct": 5.0},
            "fig8_servo": {"rise_time_s": 0.013, "settling_time_s": math.nan},
            "fig10_ldob": {"rms_after_Nm": 0.01},
            "fig9_comp": {"max_error_Nm": 0.2},
            "misc": {"x": 1},
        },
        claims=[
            {
                "id": "C1",
                "figure": "fig9a",
                "statement": "Compensation reduces the error after reversals",
                "passed": True,
                "evidence": "0.12 N m vs 0.45 N m",
                "margin": "x3.7",
                "stand_ins": [
                    {"what": "no compensation", "passed": False, "evidence": "0.45 vs 0.45"}
                ],
            },
            {
                "id": "C2",
                "figure": "fig8",
                "statement": "Bad " + EVIL,
                "passed": np.bool_(False),
                "evidence": "overshoot 30 % > 20 %",
                "margin": "-10 %",
                "stand_ins": [{"what": "the reference " + EVIL, "passed": True, "evidence": "e"}],
            },
        ],
        figures=figs,
        discrepancies=[
            {"topic": "RFOB cut-off", "paper": "50 Hz", "ours": "50 Hz", "comment": "a < b"}
        ],
        meta={"version": "0.1.0", "date": "2016-10-24", "runtime": 1.5, "settings": {"dt": 5e-4}},
    )
    return out


class _Collector(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.imgs: list[dict[str, str | None]] = []
        self.badges: list[str] = []
        self.tags: list[str] = []
        self.h2: list[str] = []
        self.h3: list[str] = []
        self.external: list[str] = []
        self._in: str | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        self.tags.append(tag)
        if tag == "img":
            self.imgs.append(a)
        if tag in ("link", "iframe", "object", "embed"):
            self.external.append(tag)
        if tag == "span" and "badge" in (a.get("class") or ""):
            self._in = "badge"
        if tag in ("h2", "h3"):
            self._in = tag

    def handle_endtag(self, tag: str) -> None:
        if tag in ("span", "h2", "h3"):
            self._in = None

    def handle_data(self, data: str) -> None:
        if self._in == "badge":
            self.badges.append(data)
        elif self._in == "h2":
            self.h2.append(data)
        elif self._in == "h3":
            self.h3.append(data)


def _parse(path: Path) -> _Collector:
    p = _Collector()
    p.feed(path.read_text(encoding="utf-8"))
    p.close()
    return p


def test_every_figure_is_an_embedded_valid_png(page: Path, tmp_path: Path) -> None:
    p = _parse(page)
    assert len(p.imgs) == 2
    for img, name in zip(p.imgs, ["a.png", "b.png"], strict=True):
        src = img["src"] or ""
        prefix = "data:image/png;base64,"
        assert src.startswith(prefix)
        data = base64.b64decode(src[len(prefix) :], validate=True)
        assert data == (tmp_path / name).read_bytes()
        width, height = _png_size(data)
        assert (width, height) == (150, 100)  # figsize (3, 2) in at dpi 50
    assert "Step response " + EVIL == p.imgs[1]["alt"]  # attribute unescapes to the text


def test_page_is_self_contained_and_escaped(page: Path) -> None:
    text = page.read_text(encoding="utf-8")
    p = _parse(page)
    assert "script" not in p.tags
    assert p.external == []
    assert "http://" not in text and "https://" not in text
    assert "<script>" not in text
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt; &amp; &quot;quotes&quot;" in text
    assert "<title>twoinertia reproduction &lt;test&gt;</title>" in text


def test_claims_show_pass_and_fail_badges(page: Path) -> None:
    p = _parse(page)
    assert p.badges == ["PASS", "FAIL"]
    text = page.read_text(encoding="utf-8")
    assert "1 of 2 claims pass; 1 claim(s) also pass with a stand-in." in text
    assert "0.12 N m vs 0.45 N m" in text and "x3.7" in text
    # Each stand-in with its verdict; the one that passes is flagged, its text escaped.
    assert (
        '<li title="0.45 vs 0.45"><span class="standin fails">fails</span> no compensation' in text
    )
    assert '<span class="standin passes">PASSES</span>' in text
    assert "the reference &lt;script&gt;" in text
    assert '<a href="#fig9a">fig9a</a>' in text


def test_sections_and_metric_tables_grouped_by_figure(page: Path) -> None:
    p = _parse(page)
    assert "Where the paper does not add up" in p.h2
    assert {"Plant parameters", "Designed gains", "Claims", "Figures", "Run"} <= set(p.h2)
    # Numeric figure order, unprefixed cases last.
    assert p.h3 == ["Fig. 8", "Fig. 9", "Fig. 10", "Other cases"]
    text = page.read_text(encoding="utf-8")
    assert "0.0123" in text and ">NaN<" in text
    assert "kg m^2" in text and "N m/rad" in text and "314.2" in text
    assert "a &lt; b" in text
    assert "2016-10-24" in text and "0.0005" in text


def test_render_html_rejects_bad_input_and_writes_nothing(tmp_path: Path) -> None:
    out = tmp_path / "r.html"
    base = dict(title="t", params={}, design={}, cases={}, figures=[], discrepancies=[], meta={})
    with pytest.raises(ParameterError, match=r"claims\[0\].*passed"):
        render_html(out, claims=[{"id": "C1"}], **base)
    with pytest.raises(ParameterError, match=r"passed.*bool"):
        render_html(
            out,
            claims=[
                dict.fromkeys(["id", "figure", "statement", "evidence", "margin"], "x")
                | {"passed": "yes"}
            ],
            **base,
        )
    claim = dict.fromkeys(["id", "figure", "statement", "evidence", "margin"], "x")
    with pytest.raises(ParameterError, match=r"stand_ins.*list"):
        render_html(out, claims=[claim | {"passed": True, "stand_ins": "none"}], **base)
    with pytest.raises(ParameterError, match=r"stand_ins'\]\[0\] lacks the key\(s\) evidence"):
        render_html(
            out,
            claims=[claim | {"passed": True, "stand_ins": [{"what": "w", "passed": True}]}],
            **base,
        )
    not_png = tmp_path / "x.png"
    not_png.write_bytes(b"GIF89a")
    base_no_fig = {k: v for k, v in base.items() if k != "figures"}
    with pytest.raises(ParameterError, match="not a PNG"):
        render_html(out, claims=[], figures=[("c", not_png, "f1")], **base_no_fig)
    with pytest.raises(ParameterError, match="cannot read"):
        render_html(out, claims=[], figures=[("c", tmp_path / "nope.png", "f1")], **base_no_fig)
    assert not out.exists()
    assert list(tmp_path.glob(".r.html.*")) == []  # no temporary file left behind


def test_a_wide_metrics_table_is_transposed(tmp_path: Path) -> None:
    """More metrics than fit across a page: one row per metric, one column per case."""
    out = tmp_path / "r.html"
    wide = {f"m{i}_Hz": float(i) for i in range(20)}
    render_html(
        out,
        title="t",
        params={},
        design={},
        cases={"fig07_loops": wide, "fig08_a": {"x": 1.5}},
        claims=[],
        figures=[],
        discrepancies=[],
        meta={},
    )
    text = out.read_text(encoding="utf-8").replace("\n", "")
    fig07 = text[text.index('id="metrics-fig07"') : text.index('id="metrics-fig08"')]
    assert '<th>metric</th><th class="mono">fig07_loops</th>' in fig07
    for i in range(20):
        assert f'<tr><td class="mono">m{i}_Hz</td><td class="num">{i}</td></tr>' in fig07
    fig08 = text[text.index('id="metrics-fig08"') :]
    assert "<th>case</th><th>x</th>" in fig08  # a narrow table keeps one row per case


def test_render_html_replaces_existing_file(tmp_path: Path) -> None:
    out = tmp_path / "r.html"
    out.write_text("old")
    render_html(
        out,
        title="new",
        params={},
        design={},
        cases={},
        claims=[],
        figures=[],
        discrepancies=[],
        meta={},
    )
    assert "<h1>new</h1>" in out.read_text(encoding="utf-8")
    assert [f.name for f in tmp_path.iterdir()] == ["r.html"]


def test_write_metrics_json_is_strict_and_converts_numpy(tmp_path: Path) -> None:
    out = tmp_path / "m.json"
    payload = {
        "rms": np.float64(0.25),
        "n": np.int64(3),
        "ok": np.bool_(True),
        "settling": math.nan,
        "bounds": (-math.inf, math.inf),
        "trace": np.array([1.0, np.nan, 2.0]),
        "grid": np.arange(4).reshape(2, 2),
        "nested": {1: np.float32(0.5)},
        "path": Path("a/b.png"),
    }
    write_metrics_json(out, payload)
    text = out.read_text(encoding="utf-8")
    assert "NaN" not in text and "Infinity" not in text

    def no_constants(name: str) -> None:
        raise AssertionError(f"non-standard JSON constant {name}")

    back = json.loads(text, parse_constant=no_constants)
    assert back == {
        "rms": 0.25,
        "n": 3,
        "ok": True,
        "settling": None,
        "bounds": [None, None],
        "trace": [1.0, None, 2.0],
        "grid": [[0, 1], [2, 3]],
        "nested": {"1": 0.5},
        "path": str(Path("a/b.png")),
    }
    with pytest.raises(TypeError, match="complex"):
        write_metrics_json(out, {"z": 1j})
    assert json.loads(out.read_text(encoding="utf-8"))["rms"] == 0.25  # old file intact


def _chromium() -> str | None:
    for name in ("/usr/bin/chromium", "chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def _in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def dump_dom_with_image_check(browser: str, page: Path, tmp_path: Path) -> str:
    """The DOM of ``page`` after load, with ``data-images-ok="loaded/total"`` on the body."""
    probe = tmp_path / "probe.html"
    probe.write_text(
        page.read_text(encoding="utf-8").replace("</body>", IMAGE_CHECK_SCRIPT + "</body>"),
        encoding="utf-8",
    )
    dom = subprocess.run(
        [
            browser,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={tmp_path / 'profile-dom'}",
            "--virtual-time-budget=5000",
            "--dump-dom",
            probe.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=CHROMIUM_TIMEOUT_S,
        check=False,
    )
    assert dom.returncode == 0, dom.stderr[-2000:]
    return dom.stdout


def test_page_renders_in_headless_chromium(page: Path, tmp_path: Path) -> None:
    browser = _chromium()
    if browser is None:
        if _in_ci():
            pytest.fail("chromium not found, but CI is set: CI must install chromium")
        pytest.skip("chromium not installed (set CI=true to make this a failure)")

    dom = dump_dom_with_image_check(browser, page, tmp_path)
    assert 'data-images-ok="2/2"' in dom
    assert "Where the paper does not add up" in dom

    shot = tmp_path / "shot.png"
    res = subprocess.run(
        [
            browser,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={tmp_path / 'profile2'}",
            f"--screenshot={shot}",
            "--window-size=1200,3000",
            page.as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=CHROMIUM_TIMEOUT_S,
        check=False,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    assert _png_size(shot.read_bytes()) == (1200, 3000)
    pixels = mpimg.imread(shot)
    # Not a blank page: text, badges and figures give many distinct colours.
    assert np.unique(pixels.reshape(-1, pixels.shape[-1]), axis=0).shape[0] > 10
