"""report.html: one self-contained page per run, sweep and validation directory (figures as data URIs, no
network resource, no script), with the tables each kind of directory calls for."""

import json
from html.parser import HTMLParser

import numpy as np


class _Page(HTMLParser):
    """The tags, attributes, table rows and text of a page, as Python's own parser reads it."""

    def __init__(self):
        super().__init__()
        self.tags, self.attributes, self.rows, self.text = [], [], [], []
        self._row = None

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        self.attributes += [(tag, k, v or "") for k, v in attrs]
        if tag == "tr":
            self._row = []

    def handle_endtag(self, tag):
        if tag == "tr" and self._row is not None:
            self.rows.append(self._row)
            self._row = None

    def handle_data(self, data):
        self.text.append(data)
        if self._row is not None and data.strip():
            self._row.append(data.strip())


def read_page(path):
    parser = _Page()
    parser.feed(path.read_text())
    parser.close()
    return parser


def self_contained(page) -> None:
    """No script, no linked resource, every image embedded as a PNG data URI."""
    assert "script" not in page.tags and "link" not in page.tags and "iframe" not in page.tags
    for tag, name, value in page.attributes:
        assert "http://" not in value and "https://" not in value, (tag, name, value[:80])
        if tag == "img" and name == "src":
            assert value.startswith("data:image/png;base64,"), value[:40]


def _png(path, seed=0):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 1.5))
    ax.plot(np.random.default_rng(seed).normal(size=10))
    fig.savefig(path, dpi=50)
    plt.close(fig)


def test_a_sweep_page_has_a_row_per_run_and_the_map(tmp_path):
    from corrsim.figures.page import sweep_page

    runs = [{"run": f"run{k}", "ok": k != 2, "friction": mu, "speed": v, "fastest_band_wavelength": 0.05 + 0.01 * k,
             "fastest_band_growth_db": 0.1 * k, "dominant_wavelength": 0.1, **({"error": "error: boom"} if k == 2 else {})}
            for k, (mu, v) in enumerate(((0.3, 30.0), (0.3, 40.0), (0.6, 30.0), (0.6, 40.0)))]
    (tmp_path / "sweep_summary.json").write_text(json.dumps({"parameters": ["friction", "speed"], "runs": runs}))
    _png(tmp_path / "map.png")
    page = read_page(sweep_page(tmp_path))
    self_contained(page)
    body = page.rows[1:]                               # the first row: the header
    assert [r[0] for r in body] == ["1", "2", "3", "4"]
    assert body[2][-1] == "error: boom" and body[1][1:3] == ["0.3", "40"]
    assert sum(1 for t, k, v in page.attributes if t == "img" and k == "src") == 1


def test_a_validation_page_gives_each_statement_its_verdict(tmp_path):
    from corrsim.figures.page import validation_page

    statements = [{"figure": "4.11", "statement": "a peak at 50 Hz", "thesis": "", "corrsim": "49.1 Hz",
                   "criterion": "within 10 %", "added_after_runs": False, "holds": True},
                  {"figure": "4.16", "statement": "4 cm dominate", "thesis": "", "corrsim": "10 cm",
                   "criterion": "the 4 cm band grows most", "added_after_runs": True, "holds": False},
                  {"figure": "4.6", "statement": "not judged", "thesis": "", "corrsim": "-", "criterion": "-",
                   "added_after_runs": False, "holds": None}]
    for k in range(2):
        _png(tmp_path / f"fig{k}.png", k)
    (tmp_path / "summary.json").write_text(json.dumps({
        "quick": True, "statements": statements, "holds": 1, "assessed": 2,
        "figures": {"fig4_11_tf": str(tmp_path / "fig0.png"), "fig4_12": "fig1.png"}}))
    page = read_page(validation_page(tmp_path))
    self_contained(page)
    verdicts = {r[0]: r[-1] for r in page.rows if r and r[0].startswith("4.")}
    assert verdicts == {"4.11": "holds", "4.16": "fails (criterion set after the runs)", "4.6": "not assessed"}
    classes = [v for t, k, v in page.attributes if t == "tr" and k == "class"]
    assert classes == ["holds", "fails", "open"]
    assert sum(1 for t, k, v in page.attributes if t == "img" and k == "src") == 2     # absolute and relative


def test_a_moved_validation_directory_keeps_its_figures(tmp_path):
    """summary.json stores the figures' absolute paths: in a moved directory the page finds them beside it."""
    import shutil

    from corrsim.figures.page import validation_page

    before = tmp_path / "before"
    before.mkdir()
    _png(before / "fig4_11_tf.png")
    (before / "summary.json").write_text(json.dumps({"statements": [], "holds": 0, "assessed": 0,
                                                     "figures": {"fig4_11_tf": str(before / "fig4_11_tf.png")}}))
    shutil.move(before, tmp_path / "after")
    page = read_page(validation_page(tmp_path / "after"))
    assert [v[:22] for t, k, v in page.attributes if t == "img" and k == "src"] == ["data:image/png;base64,"]
