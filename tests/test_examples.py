"""The example scripts in ``examples/`` run and print what they should."""

from __future__ import annotations

import itertools
import json
import math
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"


def _run(script: str, *args: str, cwd: Path) -> str:
    out = subprocess.run([sys.executable, str(EXAMPLES / script), *args], cwd=cwd,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout


def _exact_smokers() -> dict[str, float]:
    """Brute-force marginals of the script's Friends-and-Smokers program (64 worlds).

    The world's score sums the weights of the satisfied ground clauses of the CNF.
    """
    people = ["Anna", "Bob", "Chris", "Dan"]
    friends = {("Anna", "Bob"), ("Bob", "Anna"), ("Bob", "Chris"), ("Chris", "Bob")}
    unknown = ["Smokes(Bob)", "Smokes(Chris)"] + [f"Cancer({p})" for p in people]
    z, mass = 0.0, dict.fromkeys(unknown, 0.0)
    for values in itertools.product([False, True], repeat=len(unknown)):
        world = dict(zip(unknown, values, strict=True))
        world.update({"Smokes(Anna)": True, "Smokes(Dan)": False})
        score = sum(1.5 for p in people
                    if not world[f"Smokes({p})"] or world[f"Cancer({p})"])
        # Alchemy divides the 1.1 between the formula's two CNF clauses (0.55 each)
        for x, y in itertools.product(people, people):
            sx, sy = world[f"Smokes({x})"], world[f"Smokes({y})"]
            if (x, y) not in friends:
                score += 1.1
            else:
                score += 0.55 * (sx or not sy) + 0.55 * (sy or not sx)
        weight = math.exp(score)
        z += weight
        for atom in unknown:
            mass[atom] += weight * world[atom]
    return {atom: m / z for atom, m in mass.items()}


def _table(text: str) -> dict[str, list[float]]:
    rows = {}
    for line in text.splitlines()[1:]:
        name, *values = line.split()
        rows[name] = [float(v) for v in values]
    return rows


def test_infer_smokers_matches_enumeration(tmp_path):
    out = _run("infer_smokers.py", cwd=tmp_path)
    assert out.splitlines()[0].split() == ["atom", "exact", "bp", "mcsat"]
    rows = _table(out)
    exact = _exact_smokers()
    assert set(rows) == set(exact)
    for atom, (p_exact, p_bp, p_mcsat) in rows.items():
        assert p_exact == pytest.approx(exact[atom], abs=2e-6), atom
        assert p_bp == pytest.approx(exact[atom], abs=0.03), atom   # loopy BP is approximate
        assert p_mcsat == pytest.approx(exact[atom], abs=0.03), atom
    assert rows["Cancer(Dan)"] == [0.5, 0.5, 0.5]     # no clause touches it
    assert list(tmp_path.iterdir()) == []              # nothing written in the working folder


def test_learn_weights_agrees_with_learnwts(tmp_path):
    out = _run("learn_weights.py", cwd=tmp_path)
    lines = out.splitlines()
    table = {}
    for line in lines[1:6]:
        *text, w_pll, w_cg = line.split()
        table[" ".join(text)] = (float(w_pll), float(w_cg))
    # the same program and data through the command line must give the same weights
    script = (EXAMPLES / "learn_weights.py").read_text()
    program = re.search(r'PROGRAM = """\\\n(.*?)"""', script, re.S).group(1)
    training = re.search(r'TRAINING = """\\\n(.*?)"""', script, re.S).group(1)
    (tmp_path / "p.mln").write_text(program)
    (tmp_path / "t.db").write_text(training)
    hmlv = Path(sys.executable).with_name("hmlv")
    for flag, column in (("-g", 0), ("-d", 1)):
        args = [str(hmlv), "learnwts", flag, "-i", "p.mln", "-t", "t.db", "-o", "o.mln",
                "--quiet"] + (["-ne", "Smokes,Cancer"] if flag == "-d" else [])
        done = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        written = {m.group(2).strip(): float(m.group(1)) for m in
                   re.finditer(r"^// (\S+)\s+(.*)$", (tmp_path / "o.mln").read_text(), re.M)}
        assert written["Smokes(x) => Cancer(x)"] == pytest.approx(
            table["Smokes(x) => Cancer(x)"][column], abs=1e-3)
        assert written["Friends(x,y) => (Smokes(x) <=> Smokes(y))"] == pytest.approx(
            table["Friends(x,y) => (Smokes(x) <=> Smokes(y))"][column], abs=1e-3)
    # every training smoker has cancer and smoking follows friendship: both rules positive
    for formula in ("Smokes(x) => Cancer(x)", "Friends(x,y) => (Smokes(x) <=> Smokes(y))"):
        assert table[formula][0] > 1 and table[formula][1] > 0.5
    assert lines[-1].startswith("cg: ")


def _iou(a, b) -> float:
    ax, ay, aw, ah = a
    bx, by, bw, bh = b
    w = max(0.0, min(ax + aw, bx + bw) - max(ax, bx))
    h = max(0.0, min(ay + ah, by + bh) - max(ay, by))
    return w * h / (aw * ah + bw * bh - w * h)


def _detections(out: str) -> dict[str, list[tuple[str, tuple]]]:
    found: dict[str, list] = {}
    current = None
    for line in out.splitlines():
        if not line.startswith(" "):
            current = line.split()[0]
            found[current] = []
        else:
            m = re.match(r"\s+(\w+)\s+\((\d+), (\d+), (\d+), (\d+)\)\s+p=([\d.]+)", line)
            assert m, line
            found[current].append((m.group(1), tuple(int(m.group(i)) for i in range(2, 6))))
    return found


def test_detect_shapes_finds_the_noise_free_objects(tmp_path):
    out = _run("detect_shapes.py", cwd=tmp_path)
    truth = json.loads((EXAMPLES / "synthetic" / "truth.json").read_text())
    found = _detections(out)
    assert set(found) == {e["image"] for e in truth["images"]}
    for entry in truth["images"]:
        if entry["noise"] != "none":
            continue
        labels = Counter(label for label, _ in found[entry["image"]])
        assert labels == Counter(o["label"] for o in entry["objects"]), entry["image"]
        for obj in entry["objects"]:
            assert any(label == obj["label"] and _iou(box, obj["bbox"]) >= 0.5
                       for label, box in found[entry["image"]]), (entry["image"], obj)


def test_layer_by_layer_reports_each_layer(tmp_path):
    out = _run("layer_by_layer.py", cwd=tmp_path)
    lines = out.splitlines()
    assert re.match(r"layer 0: 8 primitives \(line 8\)", lines[0])   # two squares, 4 sides each
    layers = [m.group(1) for m in re.finditer(r"^  (layer\d+):", out, re.M)]
    assert layers[:5] == [f"layer{i}" for i in range(1, 6)]
    squares = re.findall(r"^    square\((LS\d+),(LS\d+)\)\s+([\d.]+)$", out, re.M)
    assert squares and all(0.5 <= float(p) <= 1 for _, _, p in squares)
    boxes = [tuple(int(v) for v in m) for m in
             re.findall(r"^detections: square \((\d+), (\d+), (\d+), (\d+)\)", out, re.M)]
    truth = json.loads((EXAMPLES / "synthetic" / "truth.json").read_text())
    objects = next(e for e in truth["images"] if e["image"] == "synth_0002.png")["objects"]
    assert len(boxes) == 2
    for obj in objects:
        assert max(_iou(b, obj["bbox"]) for b in boxes) >= 0.8
