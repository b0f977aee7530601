"""What an FMU's user sees: the documentation page renders in a real browser, and model.png.

Each FMU's documentation/index.html is opened in headless Chromium (Debian's `chromium`,
installed with apt-get when missing and running as root). A copy of the page with a small
script appended reports what the browser laid out: every <math> must be laid out as MathML
(display "block math" or "inline math", non-zero size: no raw TeX, no missing renderer),
every image loaded, every inline SVG drawn; the visible text carries no TeX markup and no
internal label. A screenshot of each page is written to target/doc-screens/ for a person to
look at. model.png must be a real picture (not blank, not one colour).
"""

import json
import os
import re
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path

import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
SCREENS = ROOT / "target" / "doc-screens"

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--hide-scrollbars",
]

# What a page must never show: TeX commands and groups, the paper's LaTeX labels, paths.
RAW_TEX = re.compile(r"\\[a-zA-Z]+|\$|_\{|\^\{")
INTERNAL = ["MODEL.md", "docs/", "fmus/", "eyacl", "tmodpara", "tfc", "erollcontrol",
            "eslidsurp", "esliduy", "exprop", "ekprop", "evectoc", "eoceancurrent"]

CHECK_SCRIPT = """
<script>
(function () {
  const r = {math: [], broken: [], svg: [], text: document.body.innerText};
  for (const m of document.querySelectorAll('math')) {
    const b = m.getBoundingClientRect();
    r.math.push([b.width, b.height, getComputedStyle(m).display]);
  }
  for (const i of document.querySelectorAll('img')) {
    if (!i.complete || i.naturalWidth === 0) r.broken.push(i.getAttribute('src'));
  }
  for (const s of document.querySelectorAll('svg')) {
    const b = s.getBoundingClientRect();
    r.svg.push([b.width, b.height, s.querySelectorAll('path,line,circle').length]);
  }
  const pre = document.createElement('pre');
  pre.id = 'render-check';
  pre.textContent = JSON.stringify(r);
  document.body.appendChild(pre);
})();
</script>
"""


def _is_root():
    return hasattr(os, "geteuid") and os.geteuid() == 0


@pytest.fixture(scope="session")
def chromium():
    exe = shutil.which("chromium")
    if exe is None and _is_root():
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        for args in (["apt-get", "update", "-qq"], ["apt-get", "install", "-y", "-qq", "chromium"]):
            print("$", " ".join(args))
            subprocess.run(args, check=True, env=env)
        exe = shutil.which("chromium")
    if exe is None:
        pytest.fail("Debian's chromium is needed for the documentation test: apt-get install chromium")
    return exe


def _run_chromium(exe, *args):
    with tempfile.TemporaryDirectory() as profile:
        out = subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args],
                             capture_output=True, text=True, timeout=180)
    return out


def _fmus(dist_dir):
    fmus = sorted(dist_dir.glob("*.fmu"))
    assert fmus, f"no .fmu files in {dist_dir}"
    return fmus


def test_documentation_renders_in_chromium(dist_dir, chromium, tmp_path):
    SCREENS.mkdir(parents=True, exist_ok=True)
    for fmu in _fmus(dist_dir):
        out_dir = tmp_path / fmu.stem
        with zipfile.ZipFile(fmu) as z:
            z.extractall(out_dir)
        page = out_dir / "documentation" / "index.html"
        html = page.read_text(encoding="utf-8")
        # Offline: nothing is fetched from anywhere.
        assert not re.search(r"""(src|href)=["']?(https?:)?//""", html), f"{fmu.name}: external resource"
        assert "<script" not in html, f"{fmu.name}: the page needs no script"

        checked = out_dir / "documentation" / "check.html"
        checked.write_text(html.replace("</body>", CHECK_SCRIPT + "</body>"), encoding="utf-8")
        dom = _run_chromium(chromium, "--dump-dom", checked.as_uri())
        m = re.search(r'<pre id="render-check">(.*?)</pre>', dom.stdout, re.S)
        assert m, f"{fmu.name}: chromium rendered nothing: {dom.stderr[-2000:]}"
        report = json.loads(m.group(1).replace("&quot;", '"').replace("&lt;", "<")
                            .replace("&gt;", ">").replace("&amp;", "&"))

        assert report["broken"] == [], f"{fmu.name}: images that did not load: {report['broken']}"
        assert report["math"], f"{fmu.name}: the page shows no equation"
        for w, h, display in report["math"]:
            assert "math" in display and w > 0 and h > 0, \
                f"{fmu.name}: an equation is not laid out as MathML ({display}, {w}x{h})"
        if fmu.stem != "Trivial":
            assert report["svg"], f"{fmu.name}: no frames drawing"
        for w, h, n in report["svg"]:
            assert w > 300 and h > 150 and n > 20, f"{fmu.name}: drawing {w}x{h} with {n} parts"
        text = report["text"]
        assert not RAW_TEX.search(text), f"{fmu.name}: raw TeX: {RAW_TEX.search(text).group(0)!r}"
        for label in INTERNAL:
            assert not re.search(rf"\b{re.escape(label)}\b", text), f"{fmu.name}: shows {label!r}"
        for heading in ["Inputs and outputs", "Parameters", "Interfaces and step sizes",
                        "Example with fmpy", "Known limitations"]:
            assert heading in text, f"{fmu.name}: no section {heading!r}"

        shot = SCREENS / f"{fmu.stem}.png"
        _run_chromium(chromium, "--window-size=1280,2400", f"--screenshot={shot}", page.as_uri())
        with Image.open(shot) as im:
            colours = im.convert("L").getextrema()
        assert colours[0] < 60 and colours[1] > 200, f"{fmu.name}: screenshot is blank {colours}"
        print(f"screenshot of {fmu.name}'s documentation: {shot}")


def test_model_png_is_a_picture(dist_dir):
    for fmu in _fmus(dist_dir):
        with zipfile.ZipFile(fmu) as z:
            assert "model.png" in z.namelist(), f"{fmu.name}: no model.png"
            with z.open("model.png") as f:
                im = Image.open(f)
                im.load()
        assert im.format == "PNG" and im.size == (256, 256), (fmu.name, im.format, im.size)
        grey = im.convert("L")
        lo, hi = grey.getextrema()
        assert hi - lo > 100, f"{fmu.name}: model.png is one colour"
        # A drawing, not a speck: at least 5 % of the pixels are not background white.
        inked = sum(grey.histogram()[:230])
        assert inked > 0.05 * 256 * 256, f"{fmu.name}: model.png is nearly empty ({inked} px)"


def test_the_pages_fmpy_examples_run(dist_dir):
    """The example on each page is real code: it runs against the FMUs of dist/."""
    import html as html_module
    import sys

    for fmu in _fmus(dist_dir):
        with zipfile.ZipFile(fmu) as z:
            page = z.read("documentation/index.html").decode("utf-8")
        m = re.search(r'<h2 id="example">.*?<pre><code>(.*?)</code></pre>', page, re.S)
        assert m, f"{fmu.name}: no example"
        code = html_module.unescape(m.group(1))
        out = subprocess.run([sys.executable, "-c", code], cwd=dist_dir, capture_output=True,
                             text=True, timeout=300)
        assert out.returncode == 0, f"{fmu.name}'s example failed:\n{out.stderr[-3000:]}"
        assert out.stdout.strip(), f"{fmu.name}'s example printed nothing"
