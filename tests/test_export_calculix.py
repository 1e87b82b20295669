"""The CalculiX export: the decks' structure, read back card by card (no ccx needed)."""

from __future__ import annotations

import copy
import re
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT

from thermocontact import SceneError, Scene, load_scene
from thermocontact.catalogue import example_dict, pressed_block
from thermocontact.export_calculix import (CalculixExportError, calculix_decks, export_command,
                                           write_calculix)

EXAMPLES = ROOT / "examples"


def cards(text: str) -> list[tuple[str, dict[str, str], list[list[str]]]]:
    """(keyword, parameters, data lines split at commas) of each card; comments dropped."""
    out = []
    for line in text.splitlines():
        if line.startswith("**") or not line.strip():
            continue
        if line.startswith("*"):
            parts = [p.strip() for p in line[1:].split(",")]
            params = {}
            for p in parts[1:]:
                k, _, v = p.partition("=")
                params[k.strip().upper()] = v.strip().upper()
            out.append((parts[0].upper(), params, []))
        else:
            out[-1][2].append([f.strip() for f in line.split(",") if f.strip()])
    return out


class Deck:
    def __init__(self, text: str) -> None:
        self.text = text
        self.cards = cards(text)
        self.nodes: dict[int, tuple[float, float, float]] = {}
        self.elements: dict[int, tuple[str, list[int]]] = {}
        self.nsets: dict[str, set[int]] = {}
        self.elsets: dict[str, set[int]] = {}
        self.surfaces: dict[str, list[tuple[int, str]]] = {}
        self.amplitudes: dict[str, list[float]] = {}
        for kw, prm, data in self.cards:
            if kw == "NODE":
                for d in data:
                    self.nodes[int(d[0])] = tuple(float(v) for v in d[1:4])
                    if "NSET" in prm:
                        self.nsets.setdefault(prm["NSET"], set()).add(int(d[0]))
            elif kw == "ELEMENT":
                for d in data:
                    self.elements[int(d[0])] = (prm["TYPE"], [int(v) for v in d[1:]])
                    self.elsets.setdefault(prm["ELSET"], set()).add(int(d[0]))
            elif kw == "NSET":
                s = self.nsets.setdefault(prm["NSET"], set())
                if "GENERATE" in prm:
                    a, b, c = (int(v) for v in data[0])
                    s.update(range(a, b + 1, c))
                else:
                    s.update(int(v) for d in data for v in d)
            elif kw == "SURFACE":
                assert prm["TYPE"] == "ELEMENT"
                self.surfaces[prm["NAME"]] = [(int(d[0]), d[1].upper()) for d in data]
            elif kw == "AMPLITUDE":
                self.amplitudes[prm["NAME"]] = [float(v) for d in data for v in d]

    def all(self, kw: str):
        return [(p, d) for k, p, d in self.cards if k == kw]

    def one(self, kw: str):
        found = self.all(kw)
        assert len(found) == 1, f"{len(found)} *{kw} cards"
        return found[0]


def decks(name: str) -> dict[str, Deck]:
    return {k: Deck(v) for k, v in calculix_decks(EXAMPLES / f"{name}.toml").items()}


@pytest.fixture(scope="module")
def example1():
    return decks("example1")


@pytest.fixture(scope="module")
def example2():
    return decks("example2")


@pytest.fixture(scope="module")
def hertz():
    return decks("hertz")


def check_consistent(d: Deck, increments: int) -> None:
    """Every set, surface and amplitude referenced is defined; element nodes exist;
    the surface faces are element faces; one step of fixed increments."""
    for e, (etype, conn) in d.elements.items():
        assert etype in ("CPE8", "CPE8R", "CPE4")
        assert len(conn) == (8 if etype.startswith("CPE8") else 4)
        assert all(n in d.nodes for n in conn)
        xy = np.array([d.nodes[n][:2] for n in conn[:4]])
        area = 0.5 * np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1])
        assert area > 0, f"element {e} is not counter-clockwise"
    assert all(z == 0.0 for (_, _, z) in d.nodes.values())
    assert d.nsets["NALL"] == set(d.nodes)
    for name, faces in d.surfaces.items():
        assert faces, name
        assert all(e in d.elements and f in ("S1", "S2", "S3", "S4") for e, f in faces)
    used_amps = set()
    for kw in ("BOUNDARY", "CLOAD", "DLOAD", "DFLUX", "FILM"):
        for prm, data in d.all(kw):
            if "AMPLITUDE" in prm:
                used_amps.add(prm["AMPLITUDE"])
            for row in data:
                if kw == "BOUNDARY":
                    assert row[0] in d.nsets, f"*BOUNDARY on undefined node set {row[0]}"
                    assert (row[1], row[2]) in (("1", "1"), ("2", "2"), ("1", "2"), ("11", "11"))
                elif kw == "CLOAD":
                    assert int(row[0]) in d.nodes
                else:
                    assert int(row[0]) in d.elements
                    assert re.fullmatch(r"[PSF][1-4]", row[1].upper())
    assert used_amps == set(d.amplitudes)
    for name in d.amplitudes:
        assert len(d.amplitudes[name]) == 4
    for prm, data in d.all("SOLID SECTION"):
        assert prm["ELSET"] in d.elsets
        assert prm["MATERIAL"] in {p["NAME"] for p, _ in d.all("MATERIAL")}
    assert set().union(*d.elsets.values()) == set(d.elements)
    sections = {p["ELSET"] for p, _ in d.all("SOLID SECTION")}
    assert sections == set(d.elsets)
    interactions = {p["NAME"] for p, _ in d.all("SURFACE INTERACTION")}
    for prm, data in d.all("CONTACT PAIR"):
        assert prm["TYPE"] == "SURFACE TO SURFACE"
        assert prm["INTERACTION"] in interactions
        slave, master = data[0]
        assert slave in d.surfaces and master in d.surfaces
    for prm, _ in d.all("CONTACT PRINT"):
        assert prm["SLAVE"] in d.surfaces and prm["MASTER"] in d.surfaces
    # one step of `increments` fixed increments of 1 (amplitudes reach 1 at its end)
    (prm, _), = d.all("STEP")
    kw = [k for k, _, _ in d.cards]
    assert kw.count("STEP") == 1 and kw.count("END STEP") == 1 and kw[-1] == "END STEP"
    _, data = d.one("COUPLED TEMPERATURE-DISPLACEMENT")
    assert [float(v) for v in data[0]] == [1.0, float(increments)]
    assert d.all("COUPLED TEMPERATURE-DISPLACEMENT")[0][0] == {"STEADY STATE": "", "DIRECT": ""}
    assert int(prm["INC"]) >= increments
    for name, v in d.amplitudes.items():
        assert v[2] == increments and v[3] == 1.0
    # model data before the step, history data inside it
    step = kw.index("STEP")
    for k in ("NODE", "ELEMENT", "MATERIAL", "CONTACT PAIR", "SURFACE INTERACTION", "AMPLITUDE"):
        assert all(i < step for i, x in enumerate(kw) if x == k), k
    for k in ("CLOAD", "DLOAD", "DFLUX", "FILM", "NODE FILE", "CONTACT FILE"):
        assert all(i > step for i, x in enumerate(kw) if x == k), k


def friction(d: Deck) -> float | None:
    f = d.all("FRICTION")
    return None if not f else float(f[0][1][0][0])


# --------------------------------------------------------------------------
def test_example1_decks(example1):
    assert sorted(example1) == ["mu_0.1/example1.inp", "mu_0.3/example1.inp", "mu_0/example1.inp"]
    for path, d in example1.items():
        check_consistent(d, 10)
        plate = d.elsets["E_PLATE"]
        assert len(plate) == 56 and len(d.nsets["N_PLATE"]) == 199
        assert all(d.elements[e][0] == "CPE8" for e in plate)
        assert d.nsets["N_PLATE"] == set(range(1, 200))
        assert len(d.nsets["N_PLATE_TOP"]) == 17 and len(d.surfaces["S_PLATE_TOP"]) == 8
        assert all(d.nodes[n][1] == 10.0 for n in d.nsets["N_PLATE_TOP"])
        # the rigid plane: a strip behind y = 10, every node held
        strip = d.nsets["NRIGID_UPPER_P0"]
        assert all(d.nodes[n][1] >= 10.0 for n in strip)
        assert ["NRIGID_UPPER_P0", "1", "2", "0."] in d.all("BOUNDARY")[0][1]
        face_nodes = {n for e, f in d.surfaces["SRIGID_UPPER_P0"]
                      for n in d.elements[e][1][:2]}
        assert all(d.nodes[n][1] == 10.0 for n in face_nodes)
        xs = [d.nodes[n][0] for n in face_nodes]
        assert min(xs) < 0.0 and max(xs) > 10.0
        mu = {"mu_0": None, "mu_0.1": 0.1, "mu_0.3": 0.3}[path.split("/")[0]]
        assert friction(d) == mu
        # the loads of the scene
        bnd = [(p.get("AMPLITUDE"), tuple(r)) for p, data in d.all("BOUNDARY") for r in data]
        assert ("CONSTANT", ("N_PLATE_LEFT", "1", "1", "0")) in bnd
        assert ("CONSTANT", ("N_PLATE_BOTTOM", "2", "2", "0")) in bnd
        assert ("RAMP", ("N_PLATE_BOTTOM", "11", "11", "100")) in bnd
        assert ("CONSTANT", ("NRIGID_UPPER_P0", "11", "11", "0")) in bnd
        assert d.amplitudes["RAMP"] == [0.0, 0.0, 10.0, 1.0]
        assert d.amplitudes["CONSTANT"] == [0.0, 1.0, 10.0, 1.0]
        assert len(d.all("GAP CONDUCTANCE")) == 1
        assert "thermocontact" in d.text.splitlines()[2] and "example1" in d.text


def test_example2_decks(example2):
    assert len(example2) == 3
    for path, d in example2.items():
        check_consistent(d, 10)
        assert len(d.elsets["E_BODY1"]) == 50 and len(d.elsets["E_BODY2"]) == 75
        assert len(d.nsets["N_BODY1"]) == 181 and len(d.nsets["N_BODY2"]) == 266
        assert len(d.nodes) == 181 + 266            # no rigid strip
        (prm, data), = d.all("CONTACT PAIR")
        assert data[0] == ["S_BODY1_BOTTOM", "S_BODY2_TOP"]
        assert len(d.surfaces["S_BODY1_BOTTOM"]) == 10 and len(d.surfaces["S_BODY2_TOP"]) == 15
        assert {d.nodes[n][1] for e, _ in d.surfaces["S_BODY1_BOTTOM"]
                for n in d.elements[e][1]} >= {0.05}
        assert friction(d) == {"mu_0": None, "mu_0.1": 0.1, "mu_0.3": 0.3}[path.split("/")[0]]
        assert not d.all("CLEARANCE")                # the geometric gap of 0.05 mm


def test_hertz_deck(hertz):
    (path, d), = hertz.items()
    assert path == "mu_0/hertz.inp"
    check_consistent(d, 10)
    assert len(d.elsets["E_BLOCK"]) == 48 * 24
    assert friction(d) is None
    # the pressure on the block's top: one P<face> per top edge, ramped, 10 MPa
    (prm, data), = d.all("DLOAD")
    assert prm["AMPLITUDE"] == "RAMP" and len(data) == 48
    assert all(float(r[2]) == 10.0 for r in data)
    # the parabolic cylinder: face nodes on y = -x^2 / (2 R), R = 100
    for e, f in d.surfaces["SRIGID_CYLINDER_P0"]:
        for n in d.elements[e][1][:2] + [d.elements[e][1][4]]:
            x, y, _ = d.nodes[n]
            assert y == pytest.approx(-x * x / 200.0, abs=1e-12)
    # the cylinder is adiabatic: no gap conductance
    assert not d.all("GAP CONDUCTANCE")
    assert "free modes (block: ty)" in d.text


def test_write_calculix_files(tmp_path):
    other = tmp_path / "out" / "mu_0.3" / "example1.frd"
    other.parent.mkdir(parents=True)
    other.write_text("results of an earlier run")
    paths = write_calculix(EXAMPLES / "example1.toml", tmp_path / "out", substeps=2)
    assert [p.relative_to(tmp_path / "out").as_posix() for p in paths] == \
        ["mu_0/example1.inp", "mu_0.1/example1.inp", "mu_0.3/example1.inp"]
    assert other.read_text() == "results of an earlier run"     # not the export's: kept
    d = Deck(paths[2].read_text())
    check_consistent(d, 20)
    assert not list((tmp_path / "out").rglob(".*tmp*"))


def test_export_command(tmp_path, capsys):
    assert export_command(EXAMPLES / "example2.toml", tmp_path) == 0
    out = capsys.readouterr().out
    assert "mu_0.1/example2.inp" in out and "ccx -i example2" in out


def test_gap_override_is_a_clearance():
    d = example_dict("example2")
    d["contact"]["pairs"][0]["gap"] = 0.02
    d["contact"]["friction"]["mu"] = 0.2
    deck = Deck(next(iter(calculix_decks(Scene.from_dict(d, "e2")).values())))
    (prm, _), = deck.all("CLEARANCE")
    assert prm == {"SLAVE": "S_BODY1_BOTTOM", "MASTER": "S_BODY2_TOP", "VALUE": "0.02"}
    assert friction(deck) == 0.2


def test_tractions_fluxes_films_q4():
    d = pressed_block(mesh={"type": "rectangle", "x": [0.0, 4.0], "y": [0.01, 2.0], "nx": 4,
                            "ny": 2, "element": "Q4"},
                      traction=[{"boundary": "right", "tx": -2.0, "ty": 1.0}],
                      heat_flux=[{"boundary": "left", "q": 0.5, "ramp": False}],
                      convection=[{"boundary": "right", "h": 0.01, "t_inf": 20.0, "ramp": True}],
                      temperature=[{"boundary": "top", "value": 50.0}])
    deck = Deck(next(iter(calculix_decks(Scene.from_dict(d, "block")).values())))
    check_consistent(deck, 2)
    assert all(t == "CPE4" for t, _ in deck.elements.values())
    # consistent nodal forces of the traction add up to traction x edge length (1.99 mm)
    (prm, data), = deck.all("CLOAD")
    fx = sum(float(r[2]) for r in data if r[1] == "1")
    fy = sum(float(r[2]) for r in data if r[1] == "2")
    assert fx == pytest.approx(-2.0 * 1.99) and fy == pytest.approx(1.0 * 1.99)
    assert prm["AMPLITUDE"] == "RAMP"
    (prm, data), = deck.all("DFLUX")
    assert prm["AMPLITUDE"] == "CONSTANT" and {r[2] for r in data} == {"0.5"}
    (prm, data), = deck.all("FILM")
    assert prm["AMPLITUDE"] == "RAMP" and all(r[2:] == ["20", "0.01"] for r in data)


def unsupported(d: dict) -> CalculixExportError:
    with pytest.raises(CalculixExportError) as e:
        calculix_decks(Scene.from_dict(d, "bad.toml"))
    assert isinstance(e.value, SceneError)
    return e.value


def test_unsupported_features_are_errors(tmp_path):
    d = example_dict("example1")
    d["bodies"]["plate"]["gauss"] = 4
    e = unsupported(d)
    assert e.key == "bodies.plate.gauss" and "no CalculiX element" in e.reason
    assert str(e).startswith("bad.toml: bodies.plate.gauss: ")

    d = example_dict("example2")
    d["contact"]["pairs"][0]["normal"] = [0.001, -1.0]   # tilted: the pairs still match
    d["contact"]["pairs"][0]["tolerance"] = 1e-3
    e = unsupported(d)
    assert e.key == "contact.pairs[0].normal"

    d = pressed_block(convection=[{"boundary": "right", "h": 0.01, "t_inf": 20.0},
                                  {"boundary": "right", "h": 0.02, "t_inf": 10.0}],
                      temperature=[{"boundary": "top", "value": 50.0}])
    e = unsupported(d)
    assert e.key == "bodies.plate.convection[1]" and "replaces" in e.reason

    d = pressed_block(traction=[{"boundary": "right", "tx": 1.0, "ramp": True},
                                {"boundary": "top", "tx": 1.0, "ramp": False}])
    e = unsupported(d)
    assert e.key == "bodies.plate.traction[1]" and "amplitude" in e.reason

    d = example_dict("example1")
    d["bodies"]["plate-1"] = d["bodies"].pop("plate")
    d["contact"]["pairs"][0]["body1"] = "plate-1"
    d["bodies"]["plate_1"] = copy.deepcopy(d["bodies"]["plate-1"])
    d["bodies"]["plate_1"]["mesh"]["x"] = [20.0, 30.0]
    e = unsupported(d)
    assert e.key.startswith("bodies.plate_1") and "N_PLATE_1" in e.reason

    # nothing written when the scene is rejected
    d = example_dict("example1")
    d["bodies"]["plate"]["gauss"] = 1
    bad = tmp_path / "bad.toml"
    import tomllib  # noqa: F401  (the dict is written back as TOML below)
    bad.write_text((EXAMPLES / "example1.toml").read_text().replace(
        'element = "Q8" }', 'element = "Q8" }\ngauss = 1'))
    with pytest.raises(CalculixExportError):
        write_calculix(bad, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def _steps(d):
    del d["load"]
    d["steps"] = [{"name": "a", "increments": 2}, {"name": "b", "increments": 2}]
    return d


def _amplitude(d):
    d["amplitudes"] = {"up": {"time": [0.0, 1.0], "value": [0.0, 1.0]}}
    d["bodies"]["plate"]["displacement"][0]["amplitude"] = "up"
    del d["bodies"]["plate"]["displacement"][0]["ramp"]
    return d


def _set(path, value):
    def f(d):
        cur = d
        for k in path[:-1]:
            cur = cur[k]
        cur[path[-1]] = value
        return d
    return f


@pytest.mark.parametrize("mutate,key", [
    (_steps, "steps"),
    (_set(["steps"], [{"increments": 2, "time": 2.0}]), "steps[0].time"),
    (_amplitude, "bodies.plate.displacement[0].amplitude"),
    (_set(["bodies", "plate", "temperature"], [{"boundary": "top", "value": 50.0, "start": 20.0}]),
     "bodies.plate.temperature[0].start"),
    (_set(["bodies", "plate", "temperature"], [{"boundary": "top", "value": 20.0, "ramp": False},
                                               {"boundary": "top", "value": 30.0}]),
     "bodies.plate.temperature[1]"),
    (_set(["rigid", "floor", "motion"], {"ux": 0.001}), "rigid.floor.motion"),
    (_set(["rigid", "floor", "temperature"], {"value": 10.0, "start": 5.0}), "rigid.floor.temperature"),
    (_set(["contact", "pairs", 0, "interference"], 0.001), "contact.pairs[0].interference"),
    (_set(["contact", "pairs", 0, "gap"], {"x": [0.0, 4.0], "value": [0.01, 0.02]}), "contact.pairs[0].gap"),
    (_set(["contact", "pairs", 0, "thermal"], {"law": "insulated"}), "contact.pairs[0].thermal"),
])
def test_load_histories_and_thermal_laws_are_not_exported(mutate, key):
    d = pressed_block()
    if "load" not in d or key.startswith("steps["):
        d.pop("load", None)
    e = unsupported(mutate(d))
    assert e.key == key, str(e)


def test_zero_prescribed_values_are_constant_whatever_their_ramp():
    """ramp = true is the default now: a zero displacement or temperature stays CONSTANT
    in the deck (the same load), so the packaged scenes' decks did not change."""
    d = pressed_block(displacement=[{"boundary": "top", "x": 0.0, "y": -0.02}],
                      temperature=[{"boundary": "top", "value": 0.0}])
    deck = calculix_decks(Scene.from_dict(d, "z"))
    text = next(iter(deck.values()))
    lines = text.splitlines()
    amps = {lines[i + 1].split(",")[0] + ":" + lines[i + 1].split(",")[1].strip(): lines[i].split("=")[1]
            for i, ln in enumerate(lines) if ln.startswith("*BOUNDARY, AMPLITUDE")}
    assert amps["N_PLATE_TOP:1"] == "CONSTANT" and amps["N_PLATE_TOP:2"] == "RAMP"
    assert amps["N_PLATE_TOP:11"] == "CONSTANT"


def test_explicit_normal_equal_to_the_geometry_is_fine():
    d = example_dict("example2")
    d["contact"]["pairs"][0]["normal"] = [0.0, -1.0]
    assert len(calculix_decks(Scene.from_dict(d, "e2"))) == 3


def test_packaged_scene_and_loaded_scene_agree():
    sc = load_scene(EXAMPLES / "example1.toml")
    assert calculix_decks(sc) == calculix_decks(EXAMPLES / "example1.toml")
    assert isinstance(Path(sc.source), Path)


def test_the_cli_verb_writes_the_decks(tmp_path):
    """`thermocontact export SCENE --calculix DIR` writes one deck per friction case."""
    import subprocess
    import sys

    scene = Path(__file__).resolve().parents[1] / "examples" / "example1.toml"
    out = tmp_path / "ccx"
    p = subprocess.run([sys.executable, "-m", "thermocontact", "export", str(scene), "--calculix", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    decks = sorted(x.relative_to(out).as_posix() for x in out.rglob("*.inp"))
    assert decks == ["mu_0.1/example1.inp", "mu_0.3/example1.inp", "mu_0/example1.inp"]
