"""Pictures: files are produced, valid and complete; counts derived from the formation, not pixels."""

from __future__ import annotations

import math
import re
import struct
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from hetform.analyses.generate import grow
from hetform.cli import app
from hetform.core.model import make_formation
from hetform.geometry.structure import merge_order
from hetform.io.spec import load_spec
from hetform.render import draw
from hetform.render.draw import (
    LABELS_MAX_AGENTS,
    TRAJECTORY_MAX_POINTS,
    draw_formation,
    draw_spec_formation,
    edge_label,
    formation_positions,
    plot_basin,
    plot_trajectories,
)

ROOT = Path(__file__).resolve().parents[2]
SIX = ROOT / "specs" / "six-agents.yaml"
runner = CliRunner()


# ------------------------------------------------------------------ readers
def png_size(path: Path) -> tuple[int, int]:
    """Width and height from the IHDR chunk (after checking the PNG signature)."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def svg_tree(path: Path) -> ET.Element:
    """The SVG with comments kept (matplotlib writes each text as a comment before its glyphs)."""
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    return ET.parse(path, parser=parser).getroot()


def svg_ids(root: ET.Element) -> dict[str, ET.Element]:
    return {el.get("id"): el for el in root.iter() if el.get("id")}  # type: ignore[misc]


def count(ids: dict[str, ET.Element], prefix: str) -> int:
    return sum(1 for i in ids if re.fullmatch(rf"{re.escape(prefix)}-\d+(-\d+)?", i))


def text_of(group: ET.Element) -> str:
    """The text a matplotlib SVG text group draws (its comment)."""
    for el in group.iter():
        if el.tag is ET.Comment:
            return (el.text or "").strip()
    raise AssertionError("no text comment in the group")


def numbers(d: str) -> np.ndarray:
    """The coordinate pairs of an SVG path's ``d`` attribute."""
    v = [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", d)]
    return np.array(v).reshape(-1, 2)


def no_leftovers(folder: Path, expect: set[str]) -> None:
    assert {p.name for p in folder.iterdir()} == expect


@pytest.fixture(scope="module")
def six():
    f = load_spec(SIX).formation
    assert f is not None
    return f


def _dof_agents(formation) -> list[int]:
    """Agents with free DOF, counted here from the edge list (out-degree < 2)."""
    out = [0] * formation.n
    for e in formation.edges:
        out[e.tail] += 1
    return [i for i in range(formation.n) if out[i] < 2]


# ------------------------------------------------------------- formation
def test_edge_label_distance_and_bearing_angles(six):
    # spec: R1->R2 d=5; R2->R1 bearing (1,0) = 0 deg; R2->R3 (0,-1) = -90 deg; R3->R4 (-1,1)/sqrt2 = 135 deg
    assert [edge_label(six, k) for k in (0, 1, 2, 3, 4)] == [
        "d=5",
        "∠0°",
        "d=7.071",
        "∠-90°",
        "∠135°",
    ]


def test_draw_six_agents_png(six, tmp_path):
    pos, source = formation_positions(six)
    assert source == "realization"
    out = tmp_path / "six.png"
    info = draw_formation(six, pos, out, merge=merge_order(six))
    assert png_size(out) == (info.width_px, info.height_px)
    assert max(info.width_px, info.height_px) == draw.FORMATION_LONG_PX
    assert out.stat().st_size > 10_000  # non-trivial: discs, arrows and text
    n, m = six.n, six.m
    # paper Sec. V: R3 and R5 are the co-leaders (one out-edge each)
    assert [six.ids[i] for i in _dof_agents(six)] == ["R3", "R5"]
    # discs + arrows + rings, and with labels: ids + edge labels + one step number per agent
    assert info.artists == n + m + 2 + (n + m + n)
    no_leftovers(tmp_path, {"six.png"})


def test_draw_six_agents_svg_elements(six, tmp_path):
    out = tmp_path / "six.svg"
    info, source = draw_spec_formation(six, out)
    root = svg_tree(out)
    ids = svg_ids(root)
    assert count(ids, "agent") == six.n and count(ids, "edge") == six.m
    assert count(ids, "label") == six.m and count(ids, "id") == six.n
    assert count(ids, "step") == six.n
    assert sorted(int(i.split("-")[1]) for i in ids if i.startswith("leader-")) == _dof_agents(six)
    assert info.artists == 6 + 10 + 2 + 6 + 10 + 6
    # the SVG is width_px * 72 / DPI points wide
    assert float(root.get("width", "0").removesuffix("pt")) == pytest.approx(
        info.width_px * 72 / draw.DPI
    )
    # disc colours by sensing, the paper's blue!60 / red!60
    for i, a in enumerate(six.agents):
        use = next(ids[f"agent-{i}"].iter("{http://www.w3.org/2000/svg}use"))
        want = "#6666ff" if a.sensing == "distance" else "#ff6666"
        assert f"fill: {want}" in use.get("style", "")
    # texts: ids, constraints, merge steps (the paper's order: core R1 R2, then R3, R4, R6, R5)
    assert [text_of(ids[f"id-{i}"]) for i in range(6)] == list(six.ids)
    assert [text_of(ids[f"label-{k}"]) for k in range(six.m)] == [
        edge_label(six, k) for k in range(six.m)
    ]
    assert [text_of(ids[f"step-{i}"]) for i in range(6)] == ["s0", "s0", "s1", "s2", "s4", "s3"]


def test_arrows_point_from_tail_to_head(six, tmp_path):
    out = tmp_path / "six.svg"
    draw_spec_formation(six, out)
    ids = svg_ids(svg_tree(out))
    centre = []
    for i in range(six.n):
        use = next(ids[f"agent-{i}"].iter("{http://www.w3.org/2000/svg}use"))
        centre.append((float(use.get("x", "nan")), float(use.get("y", "nan"))))
    c = np.array(centre)
    for k, e in enumerate(six.edges):
        line, head = list(ids[f"edge-{k}"].iter("{http://www.w3.org/2000/svg}path"))[:2]
        start = numbers(line.get("d", ""))[0]
        tip = numbers(head.get("d", "")).mean(axis=0)
        dist = np.hypot(*(c - tip).T)
        assert np.argmin(dist) == e.head, six.edge_key(e)
        assert np.argmin(np.hypot(*(c - start).T)) == e.tail, six.edge_key(e)


def test_drawn_positions_are_the_realization_not_the_sketch(tmp_path):
    # sketch 3 apart, constraint 4: the picture must show the realized shape
    f = make_formation(
        [("A", "distance", (0, 0)), ("B", "bearing", (3, 0))],
        [("A", "B", 4.0), ("B", "A", (-1.0, 0.0))],
    )
    pos, source = formation_positions(f)
    assert source == "realization"
    assert float(np.hypot(*(pos[1] - pos[0]))) == pytest.approx(4.0, rel=1e-9)


def test_no_realization_draws_the_sketch_and_says_so(tmp_path):
    # distances 1, 1, 5 break the triangle inequality: no realization exists
    agents = [("A", "distance", (0, 0)), ("B", "distance", (1, 0)), ("C", "distance", (0, 1))]
    f = make_formation(agents, [("A", "B", 1.0), ("A", "C", 5.0), ("B", "C", 1.0)])
    out = tmp_path / "x.svg"
    info, source = draw_spec_formation(f, out)
    assert source == "sketch"
    title = [text_of(g) for g in svg_tree(out).iter() if g.get("id") == "text_1"]
    assert title and "no realization: the sketch is drawn" in title[0]
    g = make_formation(
        [(a, s) for a, s, _ in agents], [("A", "B", 1.0), ("A", "C", 5.0), ("B", "C", 1.0)]
    )
    pos, source = formation_positions(g)
    assert source == "circle" and np.allclose(np.hypot(*pos.T), 1.0)


def test_labels_can_be_switched_off(six, tmp_path):
    out = tmp_path / "six.svg"
    pos, _ = formation_positions(six)
    info = draw_formation(six, pos, out, merge=merge_order(six), labels=False)
    ids = svg_ids(svg_tree(out))
    assert count(ids, "label") == count(ids, "id") == count(ids, "step") == 0
    assert info.artists == six.n + six.m + 2


def test_large_formation_draws_without_labels_in_reasonable_time(tmp_path):
    f = grow(200, seed=1, certify=False)
    assert f.n > LABELS_MAX_AGENTS
    pos = f.sketch()  # grow places every agent on its constraints; realize is not timed here
    assert pos is not None
    t0 = time.perf_counter()
    info = draw_formation(f, pos, tmp_path / "big.png", merge=merge_order(f))
    elapsed = time.perf_counter() - t0
    assert info.artists == f.n + f.m + len(_dof_agents(f))  # labels off by default
    assert png_size(tmp_path / "big.png") == (info.width_px, info.height_px)
    assert elapsed < 30.0  # about 1 s on 2 shared cores


def test_svg_and_pdf_are_deterministic(six, tmp_path):
    for ext in ("svg", "pdf"):
        a, b = tmp_path / f"a.{ext}", tmp_path / f"b.{ext}"
        draw_spec_formation(six, a)
        draw_spec_formation(six, b)
        assert a.read_bytes() == b.read_bytes(), ext
    assert b"%PDF" == (tmp_path / "a.pdf").read_bytes()[:4]
    assert b"CreationDate" not in (tmp_path / "a.pdf").read_bytes()
    assert "<dc:date>" not in (tmp_path / "a.svg").read_text(encoding="utf-8")


def test_unknown_suffix_and_bad_positions_write_nothing(six, tmp_path):
    pos, _ = formation_positions(six)
    for name in ("six.jpg", "six"):
        with pytest.raises(ValueError, match=r"write \.png, \.svg or \.pdf"):
            draw_formation(six, pos, tmp_path / name)
    with pytest.raises(ValueError, match=r"shape \(6, 2\)"):
        draw_formation(six, pos[:5], tmp_path / "six.png")
    bad = pos.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        draw_formation(six, bad, tmp_path / "six.png")
    no_leftovers(tmp_path, set())


def test_failed_save_leaves_no_partial_file_and_keeps_the_old_one(six, tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    out = tmp_path / "six.png"
    out.write_bytes(b"old picture")

    def broken(self, fh, **kw):
        fh.write(b"\x89PNG half")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", broken)
    pos, _ = formation_positions(six)
    with pytest.raises(OSError, match="No space"):
        draw_formation(six, pos, out)
    assert out.read_bytes() == b"old picture"
    no_leftovers(tmp_path, {"six.png"})


def test_unwritable_folder_raises_oserror(six, tmp_path):
    (tmp_path / "file").write_text("x")
    pos, _ = formation_positions(six)
    with pytest.raises(OSError):
        draw_formation(six, pos, tmp_path / "file" / "six.png")
    no_leftovers(tmp_path, {"file"})


# ----------------------------------------------------------- trajectories
def synthetic_runs(target: np.ndarray, runs: int, steps: int, seed: int = 0) -> list[np.ndarray]:
    """Straight lines from a perturbed shape to the target translated by (1, 1)."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, steps)[:, None, None]
    out = []
    for _ in range(runs):
        start = target + rng.normal(scale=1.5, size=target.shape)
        out.append((1 - s) * start + s * (target + 1.0))
    return out


def test_plot_trajectories_png_and_svg(six, tmp_path):
    target, _ = formation_positions(six)
    runs = synthetic_runs(target, 2, 200)
    info = plot_trajectories(six, target, runs, tmp_path / "t.png")
    assert png_size(tmp_path / "t.png") == (info.width_px, info.height_px)
    # per run: n trajectories + start circles + end stars + initial, final and target shapes
    assert info.artists == 2 * (six.n + 2 + 3)
    info2 = plot_trajectories(six, target, runs, tmp_path / "t.svg")
    assert info2.artists == info.artists
    ids = svg_ids(svg_tree(tmp_path / "t.svg"))
    assert count(ids, "traj") == 2 * six.n
    for name in ("start", "end", "initial", "final", "target"):
        assert count(ids, name) == 2, name
    # each trajectory runs from its agent's start circle to its end star
    use = "{http://www.w3.org/2000/svg}use"
    for r in range(2):
        starts = [
            (float(u.get("x", "0")), float(u.get("y", "0"))) for u in ids[f"start-{r}"].iter(use)
        ]
        ends = [(float(u.get("x", "0")), float(u.get("y", "0"))) for u in ids[f"end-{r}"].iter(use)]
        assert len(starts) == len(ends) == six.n
        for i in range(six.n):
            d = numbers(
                next(ids[f"traj-{r}-{i}"].iter("{http://www.w3.org/2000/svg}path")).get("d", "")
            )
            assert np.allclose(d[0], starts[i], atol=1e-3) and np.allclose(
                d[-1], ends[i], atol=1e-3
            )


def test_long_trajectories_are_subsampled_keeping_the_ends():
    keep = draw._subsample(10 * TRAJECTORY_MAX_POINTS + 7)
    assert keep[0] == 0 and keep[-1] == 10 * TRAJECTORY_MAX_POINTS + 6
    assert len(keep) <= TRAJECTORY_MAX_POINTS and np.all(np.diff(keep) > 0)
    assert list(draw._subsample(5)) == [0, 1, 2, 3, 4]


def test_plot_trajectories_without_edges_and_one_step(tmp_path):
    f = make_formation([("A", "distance", (0, 0)), ("B", "bearing", (1, 0))], [])
    target = np.array([[0.0, 0.0], [1.0, 0.0]])
    info = plot_trajectories(f, target, [target[None]], tmp_path / "t.png")
    assert info.artists == f.n + 2  # no shapes to draw without edges


def test_plot_trajectories_rejects_bad_runs(six, tmp_path):
    target, _ = formation_positions(six)
    with pytest.raises(ValueError, match="empty"):
        plot_trajectories(six, target, [], tmp_path / "t.png")
    with pytest.raises(ValueError, match=r"run 0 must have shape \(T, 6, 2\)"):
        plot_trajectories(six, target, [np.zeros((5, 5, 2))], tmp_path / "t.png")
    run = synthetic_runs(target, 1, 10)[0]
    run[0, 2, 1] = np.nan
    with pytest.raises(ValueError, match="run 0 has non-finite initial"):
        plot_trajectories(six, target, [run], tmp_path / "t.png")
    with pytest.raises(ValueError, match=r"write \.png, \.svg or \.pdf"):
        plot_trajectories(six, target, [run], tmp_path / "t.gif")
    no_leftovers(tmp_path, set())


# ------------------------------------------------------------------ basin
def _marker_xy(group: ET.Element) -> np.ndarray:
    """Marker centres of a scatter: ``<use x y>`` elements, or one symmetric path each."""
    use = "{http://www.w3.org/2000/svg}use"
    xy = [(float(u.get("x", "nan")), float(u.get("y", "nan"))) for u in group.iter(use)]
    if not xy:
        paths = group.iter("{http://www.w3.org/2000/svg}path")
        xy = [tuple(numbers(p.get("d", "")).mean(axis=0)) for p in paths]
    return np.array(xy)


def test_diverged_run_is_drawn_up_to_its_last_finite_step(six, tmp_path):
    target, _ = formation_positions(six)
    run = synthetic_runs(target, 1, 10)[0]
    run[6:, 2] = np.inf  # agent R3 blows up at step 6: steps 0..5 are drawn
    info = plot_trajectories(six, target, [run], tmp_path / "t.svg")
    assert info.artists == six.n + 2 + 3
    ids = svg_ids(svg_tree(tmp_path / "t.svg"))
    starts, ends = _marker_xy(ids["start-0"]), _marker_xy(ids["end-0"])
    assert starts.shape == ends.shape == (six.n, 2)
    # data -> SVG is affine: fit it on the start markers, then the ends must be step 5
    design = np.column_stack([run[0], np.ones(six.n)])
    coef, *_ = np.linalg.lstsq(design, starts, rcond=None)
    assert np.allclose(design @ coef, starts, atol=1e-3)
    assert np.allclose(np.column_stack([run[5], np.ones(six.n)]) @ coef, ends, atol=1e-2)


def test_plot_basin(tmp_path):
    sigmas = [0.05, 0.1, 0.2, 0.4]
    fr = {
        "converged": [1.0, 0.9, 0.6, 0.2],
        "other shape": [0, 0.1, 0.3, 0.5],
        "diverged": [0, 0, 0.1, 0.3],
    }
    info = plot_basin(sigmas, fr, tmp_path / "b.png")
    assert png_size(tmp_path / "b.png") == (info.width_px, info.height_px)
    assert info.artists == 3
    plot_basin(sigmas, fr, tmp_path / "b.svg")
    ids = svg_ids(svg_tree(tmp_path / "b.svg"))
    assert count(ids, "outcome") == 3
    line = next(ids["outcome-0"].iter("{http://www.w3.org/2000/svg}path"))
    assert len(numbers(line.get("d", ""))) == len(sigmas)


@pytest.mark.parametrize(
    ("sigmas", "fractions", "match"),
    [
        ([], {"a": []}, "non-empty"),
        ([0.1], {}, "fractions is empty"),
        ([0.1, 0.2], {"a": [1.0]}, "1 fractions for 2 sigmas"),
        ([0.1], {"a": [1.5]}, r"in \[0, 1\]"),
        ([math.nan], {"a": [1.0]}, "finite"),
    ],
)
def test_plot_basin_rejects_bad_input(sigmas, fractions, match, tmp_path):
    with pytest.raises(ValueError, match=match):
        plot_basin(sigmas, fractions, tmp_path / "b.png")
    no_leftovers(tmp_path, set())


# -------------------------------------------------------------------- cli
def invoke(*args: object):
    r = runner.invoke(app, [str(a) for a in args])
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    return r


def _flat(text: str) -> str:
    return " ".join(text.split())


def test_cli_draw(tmp_path):
    out = tmp_path / "six.png"
    r = invoke("draw", SIX, "-o", out)
    assert r.exit_code == 0, r.output
    w, h = png_size(out)
    assert r.stdout == f"{out}: drawn 6 agents, 10 edges ({w} x {h} px)\n"


def test_cli_draw_title_and_no_labels(tmp_path):
    out = tmp_path / "six.svg"
    r = invoke("draw", SIX, "-o", out, "--title", "Fig. 5", "--no-labels")
    assert r.exit_code == 0, r.output
    root = svg_tree(out)
    ids = svg_ids(root)
    assert count(ids, "label") == 0 and count(ids, "agent") == 6
    assert any(el.tag is ET.Comment and (el.text or "").strip() == "Fig. 5" for el in root.iter())


def test_cli_draw_unknown_suffix_is_a_usage_error(tmp_path):
    r = invoke("draw", SIX, "-o", tmp_path / "six.jpg")
    assert r.exit_code == 2
    assert "write .png, .svg or .pdf" in _flat(r.stderr)
    no_leftovers(tmp_path, set())


def test_cli_draw_missing_spec(tmp_path):
    r = invoke("draw", tmp_path / "nope.yaml", "-o", tmp_path / "x.png")
    assert r.exit_code == 2
    assert "nope.yaml: no such file" in _flat(r.stderr)
    no_leftovers(tmp_path, set())


def test_cli_draw_invalid_spec_prints_findings(tmp_path):
    spec = tmp_path / "bad.yaml"
    spec.write_text(
        "hetform: 1\nname: bad\nagents:\n  A: {sensing: dist}\nedges: []\n", encoding="utf-8"
    )
    r = invoke("draw", spec, "-o", tmp_path / "x.png")
    assert r.exit_code == 1
    assert re.search(rf"{re.escape(str(spec))}:4:\d+: error: .*distance.*\[spec-value\]", r.stdout)
    no_leftovers(tmp_path, {"bad.yaml"})


def test_cli_draw_unwritable_output(tmp_path):
    (tmp_path / "file").write_text("x")
    r = invoke("draw", SIX, "-o", tmp_path / "file" / "six.png")
    assert r.exit_code == 2
    assert "cannot write" in _flat(r.stderr)
    no_leftovers(tmp_path, {"file"})


def test_every_shipped_spec_draws(tmp_path):
    for spec in sorted((ROOT / "specs").glob("*.yaml")):
        f = load_spec(spec).formation
        assert f is not None, spec
        out = tmp_path / f"{spec.stem}.svg"
        info, _ = draw_spec_formation(f, out)
        ids = svg_ids(svg_tree(out))
        assert count(ids, "agent") == f.n and count(ids, "edge") == f.m, spec.name
        assert info.artists >= f.n + f.m


def test_the_figure_plumbing_stays_importable_from_draw():
    from hetform.render import figure

    for name in ("FORMATS", "DPI", "MIN_SIDE_PX", "PlotInfo", "output_format"):
        assert getattr(draw, name) is getattr(figure, name), name
