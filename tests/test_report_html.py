"""report.html: self-contained (no network, figures embedded), and it renders in headless Chromium
with every image loaded and the claims table present."""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
from html.parser import HTMLParser

import pytest

from railhopf.report import ReproduceOptions, reproduce

from helpers import survey

# the cheap stages plus the brute-force one when it is available: enough figures to test the page
STAGES = ("linear", "linear_sensitivity", "linear_map", "averaging", "bifurcation")


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs, self.imgs, self.tags, self.claim_rows, self._in_claims = [], [], [], 0, 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        for k in ("src", "href", "action", "data", "poster"):
            if k in a:
                self.refs.append((tag, k, a[k]))
        if tag == "img":
            self.imgs.append(a.get("src", ""))
        if tag == "table" and a.get("id") == "claims":
            self._in_claims = 1
        elif tag == "tr" and self._in_claims and "claim-" in (a.get("id") or ""):
            self.claim_rows += 1

    def handle_endtag(self, tag):
        if tag == "table":
            self._in_claims = 0


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report_html")
    res = reproduce(survey(), out, options=ReproduceOptions(quick=True, only=STAGES))
    return out, res


def test_report_is_self_contained(report):
    out, res = report
    text = (out / "report.html").read_text(encoding="utf-8")
    p = _Collect()
    p.feed(text)
    # nothing is fetched: every src is a data URI, links are in-page anchors, no scripts, no @import
    for tag, attr, val in p.refs:
        if attr == "href":
            assert val.startswith("#"), f"<{tag} {attr}={val!r}> leaves the page"
        else:
            assert val.startswith("data:"), f"<{tag} {attr}={val[:60]!r}> is not embedded"
    assert "script" not in p.tags and "link" not in p.tags and "@import" not in text and "url(" not in text
    # each embedded image decodes to a PNG; one per figure of the summary
    figs = res.summary["figures"]
    assert len(p.imgs) == len(figs) >= 4
    for src in p.imgs:
        head, b64 = src.split(",", 1)
        assert head == "data:image/png;base64"
        assert base64.b64decode(b64)[:8] == b"\x89PNG\r\n\x1a\n"
    # the claims table has one row per claim of summary.json; sections the issue asks for are there
    assert p.claim_rows == len(res.summary["claims"]) > 0
    for anchor in ("key-numbers", "claims", "parameters", "stages", "software", "figures"):
        assert f'id="{anchor}"' in text or f"id='{anchor}'" in text
    for name in ("Kx", "conicity", "delta"):
        assert f"<code>{name}</code>" in text  # parameter table with provenance column
    assert "calibrated" in text  # Kx's provenance is shown


def test_figure_numbers_and_claim_counts_agree(report):
    """The page numbers its figures 1, 2, ... as summary.json does, names the survey's own figure
    numbers as the survey's, and prints the verdict tally of summary.json, which counts the claims
    and their statements."""
    out, res = report
    text = (out / "report.html").read_text(encoding="utf-8")
    shown = [(stem, int(n)) for stem, n in re.findall(r"<figure id='fig-([^']+)'>.*?<b>Figure (\d+)\.</b>", text)]
    listed = [(f["path"].rsplit("/", 1)[-1][:-4], f["number"]) for f in res.summary["figures"]]
    assert shown == listed and [n for _, n in listed] == list(range(1, len(listed) + 1))
    assert not re.search(r"<b>Figure \d+\.</b> Figs? \d", text)  # a bare "Fig 5" would read as the report's
    assert "The survey&#x27;s Fig 5:" in text
    claims = res.summary["claims"]
    cc = res.summary["claim_counts"]
    statements = [v for c in claims for v in c["part_verdicts"].values()]
    assert cc["n_claims"] == len(claims) == sum(cc["claims"].values())
    assert cc["n_statements"] == len(statements) == sum(cc["statements"].values())
    for v, n in cc["statements"].items():
        assert statements.count(v) == n
    tally = (f"{cc['n_claims']} claims: " + ", ".join(f"{n} {v}" for v, n in cc["claims"].items())
             + f"; {cc['n_statements']} statements: " + ", ".join(f"{n} {v}" for v, n in cc["statements"].items()))
    assert f"Verdicts: {tally} " in text
    # the report's own cross-check has a table of its own, outside the survey's claims
    assert [c["id"] for c in res.summary["checks"]] == ["vnl_fold_vs_bruteforce"]
    assert "<table id='checks'>" in text and "<tr id='check-vnl_fold_vs_bruteforce'>" in text


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


PROBE = """<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  var t = document.getElementById('claims');
  document.body.setAttribute('data-probe', ok + '/' + imgs.length + '/' + (t ? t.tBodies[0].rows.length : -1));
});
</script>"""


def test_report_renders_in_headless_chromium(report, tmp_path):
    exe = _chromium()
    if exe is None:
        pytest.skip("headless Chromium not found on PATH (chromium, chromium-browser or google-chrome); "
                    ".ci/run installs Debian's chromium package when it can (apt-get install chromium)")
    out, res = report
    # the probe goes into a copy: the report itself stays script-free
    page = tmp_path / "probe.html"
    page.write_text((out / "report.html").read_text(encoding="utf-8").replace("</body>", PROBE + "</body>"),
                    encoding="utf-8")
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--disable-dev-shm-usage", f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=5000",
           "--dump-dom", page.as_uri()]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("headless Chromium did not finish within 120 s")
    m = re.search(r'data-probe="(\d+)/(\d+)/(-?\d+)"', proc.stdout)
    assert m, f"probe attribute not found; chromium rc={proc.returncode}, stderr tail: {proc.stderr[-800:]}"
    ok, n, rows = map(int, m.groups())
    n_figs = len(res.summary["figures"])
    assert n == n_figs and ok == n, f"{ok} of {n} images loaded (summary lists {n_figs})"
    assert rows == len(res.summary["claims"])


def test_summary_matches_report(report):
    out, res = report
    assert json.loads((out / "summary.json").read_text()) == res.summary
