"""pushjax.shapes: procedural objects that load, rest on the table and follow their family."""
import dataclasses
import json

import mujoco
import numpy as np
import pytest

from pushjax import shapes
from pushjax.scene import build_scene


@pytest.fixture(scope="module")
def eval_shapes(tmp_path_factory):
    out = tmp_path_factory.mktemp("shapes")
    s = shapes.generate("eval", 10, seed=1)
    return s, shapes.write(s, out)


def test_same_seed_same_set_other_family_other_set():
    a = [s.xml for s in shapes.generate("eval", 5, seed=1)]
    assert a == [s.xml for s in shapes.generate("eval", 5, seed=1)]
    assert a != [s.xml for s in shapes.generate("train", 5, seed=1)]
    assert {s.kind for s in shapes.generate("train", 10, seed=0)} == set(shapes.KINDS)


def settle(path, steps):
    """(model, data, object body id) after ``steps`` untouched physics steps of the object's scene."""
    sc = build_scene(str(path))
    m, d = sc.model, mujoco.MjData(sc.model)
    b = sc.ids.object_body
    mujoco.mj_forward(m, d)
    z0 = d.xipos[b, 2]
    for _ in range(steps):
        mujoco.mj_step(m, d)
    return m, d, b, z0


def test_every_shape_loads_and_rests_on_the_table(eval_shapes):
    _, paths = eval_shapes
    for path in paths:
        m, d, b, z0 = settle(path, 200)  # 1 s untouched
        assert abs(d.xipos[b, 2] - z0) < 2e-3, path.name
        assert np.linalg.norm(d.xipos[b, :2] - [0.5, 0.15] - m.body_ipos[b, :2]) < 5e-3, path.name


def test_centre_of_mass_offsets_stay_within_the_family(eval_shapes):
    s, paths = eval_shapes
    lim = shapes.FAMILIES["eval"].com_offset_m
    offsets = [np.abs(build_scene(str(p)).model.body_ipos[build_scene(str(p)).ids.object_body, :2]) for p in paths[:4]]
    assert all(np.all(o <= lim + 1e-9) for o in offsets) and max(float(o.max()) for o in offsets) > 0.002


def test_compounds_are_touching_boxes_without_overlap():
    fam = shapes.FAMILIES["eval"]
    rng = np.random.default_rng(0)
    for kind in ("L", "T"):
        xml = shapes.make_shape(kind, rng, fam, f"x_{kind}").xml
        m = mujoco.MjModel.from_xml_string(xml)
        boxes = [(m.geom_pos[i, :2], m.geom_size[i, :2]) for i in range(m.ngeom)]
        assert len(boxes) == 2
        (pa, sa), (pb, sb) = boxes
        gap = np.abs(pa - pb) - (sa + sb)  # < 0 on an axis: the projections overlap there
        assert np.isclose(max(gap), 0.0, atol=1e-5), kind  # they share a face, no more, no less


def test_a_stratified_family_spans_its_size_ranges():
    # Ten training shapes: two of each kind, one from each half of the main size's range; an L's
    # or a T's width from the other half (the longest arms are the thinnest).
    fam = shapes.FAMILIES["train-stratified"]
    assert fam.stratified and not shapes.FAMILIES["eval"].stratified and not shapes.FAMILIES["train"].stratified
    assert dataclasses.replace(fam, stratified=False, stream=1) == shapes.FAMILIES["train"]  # the same ranges
    mid = lambda r: (r[0] + r[1]) / 2  # noqa: E731
    for seed in (0, 1, 2):
        by_kind = {}
        for s in shapes.generate("train-stratified", 10, seed):
            by_kind.setdefault(s.kind, []).append(s.params)
        for kind in ("L", "T"):
            (a, b) = by_kind[kind]
            assert a["arm_m"] < mid(fam.arm_length_m) <= b["arm_m"], (seed, kind)
            assert a["width_m"] >= mid(fam.arm_width_m) > b["width_m"], (seed, kind)
        (a, b) = by_kind["polygon"]
        assert a["radius_m"] < mid(fam.polygon_radius_m) <= b["radius_m"]
        (a, b) = by_kind["box"]
        assert max(a["size_m"]) / min(a["size_m"]) < mid(fam.box_aspect) <= max(b["size_m"]) / min(b["size_m"])


def test_com_in_material_tells_a_notch_from_the_material():
    # An L of arms 10 cm x 2 cm about its bounding square's centre: the centre is in the notch,
    # a point 1 mm inside either arm is material; a convex polygon holds its centroid.
    hl, w = 0.05, 0.02
    arms = [shapes._rect(hl, w / 2, 0.0, -hl + w / 2), shapes._rect(w / 2, hl - w / 2, -hl + w / 2, w / 2)]
    assert not shapes._com_in_material((0.0, 0.0), arms)
    assert shapes._com_in_material((0.0, -hl + w - 0.001), arms)
    assert shapes._com_in_material((-hl + w - 0.001, 0.02), arms)
    assert not shapes._com_in_material((-hl + w + 0.001, 0.02), arms)
    tri = np.array([[0.0, 0.0], [0.03, 0.0], [0.0, 0.03]])
    assert shapes._com_in_material((0.01, 0.01), [tri]) and not shapes._com_in_material((0.02, 0.02), [tri])


def test_the_shipped_evaluation_set_records_where_its_centres_of_mass_lie():
    import json
    import pathlib
    index = json.loads((pathlib.Path(__file__).parents[1] / "mjcf/objects/eval_set/shapes.json").read_text())
    assert sorted(n for n, v in index.items() if not v["com_in_material"]) == ["eval03_L", "eval04_T", "eval08_L"]
    drawn = shapes.generate("eval", 10, 1)
    assert index == {s.name: json.loads(json.dumps({"kind": s.kind, **s.params})) for s in drawn}


def test_the_unstratified_train_family_still_draws_the_shapes_earlier_runs_trained_on():
    # checkpoints/contact_family (config: family train, seed 0, ten shapes) trained on these.
    # Digests of the object files as generated before train-stratified existed (commit da26455).
    import hashlib
    def digest(n):
        return hashlib.sha256("".join(s.xml for s in shapes.generate("train", n, 0)).encode()).hexdigest()
    assert digest(10) == "9ac67f2a714f5e3c1426bae8920a78bab9883255805dfd67297d624d42e13616"
    assert digest(30) == "ce444affea80911613a73b794d9291bf9e867186e27f559532cceca6d929a98c"


def test_train_stratified_still_draws_the_shapes_earlier_runs_trained_on():
    # runs/cpu-famstrat-* and the fine-tune of the twelfth session (NOTES.md) trained on these;
    # digests of the object files before min_com_margin_m existed (commit 93aebb7).
    import hashlib
    def digest(n, seed):
        return hashlib.sha256("".join(s.xml for s in shapes.generate("train-stratified", n, seed)).encode()).hexdigest()
    assert digest(10, 0) == "7e849bda7835a12c88b911de3d52fd0d5606e3237a9a716c69923539a9ea0315"
    assert digest(20, 4) == "c43034cdec18e49e68116553c2ea698748d655595ff2a05193e6d2f646b36141"


def test_train_broad_stable_and_slivers_still_draw_the_shapes_earlier_runs_trained_on():
    # checkpoints/contact_family_ft30 / contact_family_anywhere (train-broad, seed 0, 30 shapes) and
    # contact_family_finetuned (train-stable, seed 23, 20 shapes); digests before irregular_squash
    # existed (commit 8746cda).
    import hashlib
    def digest(name, n, seed):
        return hashlib.sha256("".join(s.xml for s in shapes.generate(name, n, seed)).encode()).hexdigest()
    assert digest("train-broad", 30, 0) == "947ebe20b7fb48bf6762e53973a427eb3335c2d39cac4dba5face7bd84853cdd"
    assert digest("train-stable", 20, 23) == "f86a62c8442848800f69f57654e66862552deae2e088eefba7d124719273c6f0"
    # runs/cpu24-slivers-s3 and cpu25-slivers-s4 (train-slivers, seed 0, 30 shapes); before
    # footprint_inertia existed (commit 3471804).
    assert digest("train-slivers", 30, 0) == "e8d76f4923e7f7f7990f20ab0008c00f83df63726e7dc120b2fe7e74a206ab4d"


def test_the_shipped_evaluation_set_is_the_eval_familys_draw():
    import pathlib
    root = pathlib.Path(__file__).parents[1] / "mjcf/objects/eval_set"
    for s in shapes.generate("eval", 10, 1):
        assert (root / f"{s.name}.xml").read_text() == s.xml, s.name


def test_fewer_shapes_than_kinds_or_uneven_strata_still_draw_within_the_ranges():
    fam = shapes.FAMILIES["train-stratified"]
    for count in (1, 3, 12):
        drawn = shapes.generate("train-stratified", count, 0)
        assert len(drawn) == count
        for s in drawn:
            if s.kind in ("L", "T"):
                assert fam.arm_length_m[0] <= s.params["arm_m"] <= fam.arm_length_m[1]
                assert fam.arm_width_m[0] <= s.params["width_m"] <= fam.arm_width_m[1]


def test_writing_a_family_again_leaves_unchanged_files_alone(tmp_path):
    drawn = shapes.generate("train", 3, 0)
    paths = shapes.write(drawn, tmp_path)
    before = [p.stat().st_mtime_ns for p in paths]
    import time
    time.sleep(0.01)
    assert shapes.write(drawn, tmp_path) == paths
    assert [p.stat().st_mtime_ns for p in paths] == before
    assert [p.read_text() for p in paths] == [s.xml for s in drawn]


def test_unknown_family_is_a_one_line_error(capsys, tmp_path):
    with pytest.raises(SystemExit) as e:
        shapes.main(["--family", "blobs", "--out", str(tmp_path)])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "invalid choice: 'blobs'" in err[0]
    names = ("'train', 'train-stratified', 'train-stable', 'train-broad', 'train-slivers', "
             "'train-slivers-inertia', 'eval', 'eval-inertia')")
    assert names in err[0]
    with pytest.raises(shapes.ShapeFamilyError, match="unknown object family 'blobs'"):
        shapes.family("blobs")


def test_another_set_of_shapes_in_out_is_kept_without_overwrite(capsys, tmp_path):
    assert shapes.main(["--count", "2", "--no-check", "--out", str(tmp_path)]) == 0
    index = (tmp_path / "shapes.json").read_text()
    assert shapes.main(["--count", "2", "--no-check", "--out", str(tmp_path)]) == 0     # the same set again
    capsys.readouterr()
    assert shapes.main(["--count", "3", "--no-check", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "holds other shapes" in err and (tmp_path / "shapes.json").read_text() == index
    assert shapes.main(["--count", "3", "--no-check", "--out", str(tmp_path), "--overwrite"]) == 0
    capsys.readouterr()
    assert shapes.main(["--count", "3", "--seed", "2", "--no-check", "--out", str(tmp_path)]) == 2  # same names
    assert "holds other shapes" in capsys.readouterr().err
    (tmp_path / "shapes.json").write_text("[1, 2]")                                   # not an index at all
    assert shapes.main(["--count", "3", "--no-check", "--out", str(tmp_path)]) == 2


def test_an_out_that_is_a_file_is_a_one_line_error(capsys, tmp_path):
    (tmp_path / "f").write_text("x")
    assert shapes.main(["--no-check", "--out", str(tmp_path / "f")]) == 2
    assert capsys.readouterr().err.strip() == f"error: --out {tmp_path / 'f'} is a file; give a directory for the object files"


def test_min_width_is_the_hulls_smallest_width():
    assert shapes.min_width(shapes._rect(0.03, 0.01)) == pytest.approx(0.02)
    tri = np.array([[0.0, 0.0], [0.04, 0.0], [0.0, 0.03]])  # right triangle: width = its height on the hypotenuse
    assert shapes.min_width(tri) == pytest.approx(0.04 * 0.03 / 0.05)
    rot = np.array([[np.cos(0.7), -np.sin(0.7)], [np.sin(0.7), np.cos(0.7)]])
    assert shapes.min_width(shapes._rect(0.03, 0.01) @ rot.T) == pytest.approx(0.02)  # any orientation


def test_com_margin_is_the_distance_to_the_nearest_edge_inside_and_negative_outside():
    box = shapes._rect(0.03, 0.01)
    assert shapes.com_margin(box, (0.0, 0.0)) == pytest.approx(0.01)
    assert shapes.com_margin(box, (0.025, 0.0)) == pytest.approx(0.005)
    assert shapes.com_margin(box, (0.0, 0.012)) == pytest.approx(-0.002)
    assert shapes.com_margin(box[::-1], (0.0, 0.0)) == pytest.approx(0.01)  # either orientation


def test_train_stable_draws_again_only_the_shapes_that_topple():
    # Family seed 4, 20 shapes: two irregular slivers, 1.8 and 0.6 cm wide, CoM 0.7 mm inside and
    # 3.9 mm outside their footprints (they topple: NOTES.md).
    a, b = shapes.generate("train-stratified", 20, 4), shapes.generate("train-stable", 20, 4)
    limit = shapes.FAMILIES["train-stable"].min_com_margin_m
    redrawn = [x.name for x, y in zip(a, b)
               if x.xml.replace("train-stratified", "F") != y.xml.replace("train-stable", "F")]
    assert redrawn == [x.name for x in a if x.params["com_margin_m"] < limit]
    assert redrawn == ["train-stratified07_irregular", "train-stratified12_irregular"]
    assert [y.kind for y in b] == [x.kind for x in a]
    for seed, count in ((4, 20), (21, 20), (2, 30), (29, 10)):  # draws that held shapes falling untouched
        assert min(y.params["com_margin_m"] for y in shapes.generate("train-stable", count, seed)) >= limit


def test_train_stable_shapes_rest_on_the_table(tmp_path):
    # train-stable27_irregular of seed 2 (30 shapes) fell over untouched before the margin limit.
    drawn = shapes.generate("train-stable", 30, 2)
    s = drawn[27]
    assert s.kind == "irregular" and shapes.generate("train-stratified", 30, 2)[27].params["com_margin_m"] < 0
    (path,) = shapes.write([s], tmp_path)
    _, d, b, z0 = settle(path, 400)  # 2 s untouched
    assert abs(d.xipos[b, 2] - z0) < 2e-3 and d.xmat[b, 8] > 0.99


def test_train_slivers_holds_narrow_irregulars_that_do_not_fall_over_untouched():
    drawn = shapes.generate("train-slivers", 30, 0)
    irregular = [s for s in drawn if s.kind == "irregular"]
    # eval02_irregular, the lowest evaluation shape: 2.3 cm wide, CoM 4.6 mm from the edge
    assert sum(s.params["min_width_m"] < 0.035 and s.params["com_margin_m"] < 0.005 for s in irregular) >= 2
    assert min(s.params["com_margin_m"] for s in drawn) >= shapes.FAMILIES["train-slivers"].min_com_margin_m
    lo, hi = shapes.FAMILIES["train-slivers"].irregular_squash
    assert all(lo <= s.params["squash"] <= hi for s in irregular)
    assert all("squash" not in s.params for s in drawn if s.kind != "irregular")


def test_families_without_a_squash_draw_no_squash():
    """The squash draw happens only where a family asks for it: the others' shapes and
    shapes.json stay as earlier runs trained on them."""
    for name in ("train", "train-stratified", "train-stable", "train-broad", "eval", "eval-inertia"):
        assert shapes.FAMILIES[name].irregular_squash == (1.0, 1.0)
        assert all("squash" not in s.params for s in shapes.generate(name, 10, 0))


@pytest.mark.parametrize("name", ["train-slivers", "train-slivers-inertia"])
def test_the_narrowest_train_slivers_shape_rests_on_the_table(tmp_path, name):
    s = min((s for s in shapes.generate(name, 30, 0) if s.kind == "irregular"),
            key=lambda s: s.params["com_margin_m"])
    (path,) = shapes.write([s], tmp_path)
    _, d, b, z0 = settle(path, 400)  # 2 s untouched
    assert abs(d.xipos[b, 2] - z0) < 2e-3 and d.xmat[b, 8] > 0.99


def test_an_unreachable_margin_is_a_one_line_error(monkeypatch):
    fam = dataclasses.replace(shapes.FAMILIES["train-stable"], min_com_margin_m=1.0)  # 1 m: never
    monkeypatch.setitem(shapes.FAMILIES, "too-wide", fam)
    with pytest.raises(shapes.ShapeFamilyError, match="none of 101 draws has its CoM at least 1000.0 mm") as exc:
        shapes.generate("too-wide", 1, 0)
    assert "\n" not in str(exc.value)


def test_the_shipped_validation_set_is_the_eval_familys_seed_3_named_val():
    import pathlib
    root = pathlib.Path(__file__).parents[1] / "mjcf/objects/val_set"
    drawn = shapes.generate("eval", 10, 3, prefix="val")
    assert [s.name for s in drawn][:3] == ["val00_box", "val01_polygon", "val02_irregular"]
    for s, same in zip(drawn, shapes.generate("eval", 10, 3)):
        assert (root / f"{s.name}.xml").read_text() == s.xml, s.name
        assert s.params == same.params  # the prefix names the shapes, it does not change them


def test_the_larger_validation_set_is_the_eval_familys_seed_5_named_vl():
    import pathlib
    root = pathlib.Path(__file__).parents[1] / "mjcf/objects/val_large"
    drawn = shapes.generate("eval", 20, 5, prefix="vl")
    assert sorted(p.stem for p in root.glob("*.xml")) == [s.name for s in drawn]
    for s, same in zip(drawn, shapes.generate("eval", 20, 5)):
        assert (root / f"{s.name}.xml").read_text() == s.xml, s.name
        assert s.params == same.params
    assert json.loads((root / "shapes.json").read_text()) == json.loads(json.dumps(shapes._index(drawn)))


@pytest.mark.parametrize("name", [n for n in shapes.FAMILIES if n not in shapes.EVALUATION_FAMILIES])
def test_every_training_family_lies_inside_the_evaluation_ranges(name):
    # The evaluation set must be drawn from wider ranges than any training family (issue 17), so
    # that no training family can contain it: every range of a training family inside eval's.
    train, ev = shapes.FAMILIES[name], shapes.FAMILIES["eval"]
    for field in ("box_aspect", "footprint_area_m2", "polygon_sides", "polygon_radius_m",
                  "arm_length_m", "arm_width_m"):
        (lo, hi), (elo, ehi) = getattr(train, field), getattr(ev, field)
        assert elo <= lo <= hi <= ehi, (name, field)
    assert train.com_offset_m <= ev.com_offset_m and train.irregular_jitter <= ev.irregular_jitter
    assert set(train.kinds) <= set(ev.kinds) and train.stream != ev.stream


def test_train_broad_reaches_longer_and_thinner_compounds_than_train_stable():
    broad, stable = (shapes.generate(n, 30, 0) for n in ("train-broad", "train-stable"))
    arms = lambda ss: max(s.params["arm_m"] for s in ss if s.kind in ("L", "T"))  # noqa: E731
    widths = lambda ss: min(s.params["width_m"] for s in ss if s.kind in ("L", "T"))  # noqa: E731
    assert arms(broad) > 0.09 > 0.08 >= arms(stable)
    assert widths(broad) < 0.025 <= widths(stable)


def test_prism_inertia_of_a_box_is_the_textbook_one():
    m, h, a, b = 0.3, 0.04, 0.05, 0.01  # an off-centre 10 x 2 cm footprint
    c, inertia = shapes.prism_inertia([shapes._rect(a, b, 0.02, -0.01)], m, h)
    np.testing.assert_allclose(c, [0.02, -0.01], atol=1e-12)
    want = np.diag([m * ((2 * b) ** 2 + h * h) / 12, m * ((2 * a) ** 2 + h * h) / 12,
                    m * ((2 * a) ** 2 + (2 * b) ** 2) / 12])
    np.testing.assert_allclose(inertia, want, rtol=1e-9, atol=1e-15)


def test_prism_inertia_of_a_clockwise_footprint_is_a_one_line_error():
    with pytest.raises(shapes.ShapeFamilyError, match="no inertia"):
        shapes.prism_inertia([shapes._rect(0.02, 0.01)[::-1]], 0.3, 0.04)


def _without_inertial(xml: str) -> str:
    """The object file without its <inertial/> element (MuJoCo then computes the inertia from the geoms)."""
    start = xml.index("<inertial")
    return xml[:start] + xml[xml.index("/>", start) + 2:]


def _body_inertia(model, body):
    """The body's inertia tensor (3, 3) in the body frame, per kg."""
    r = np.zeros(9)
    mujoco.mju_quat2Mat(r, model.body_iquat[body])
    r = r.reshape(3, 3)
    return r @ np.diag(model.body_inertia[body]) @ r.T / model.body_mass[body]


@pytest.mark.parametrize("kind", shapes.KINDS)
def test_footprint_inertia_is_mujocos_own_inertia_of_the_geoms(kind):
    """train-slivers-inertia's explicit inertia (fullinertia) is the one MuJoCo computes from the
    shape's own geoms at uniform density (the explicit inertial removed), off-diagonal terms and
    principal axes included; the slab's of train-slivers is not, for a narrow sliver."""
    drawn = shapes.generate("train-slivers-inertia", 30, 0)
    slab = shapes.generate("train-slivers", 30, 0)
    pick = lambda ss: min((i for i, s in enumerate(ss) if s.kind == kind),  # noqa: E731
                          key=lambda i: ss[i].params["min_width_m"])
    i = pick(drawn)
    xml = drawn[i].xml
    assert "fullinertia" in xml and "diaginertia" in slab[i].xml
    explicit, derived = (mujoco.MjModel.from_xml_string(x) for x in (xml, _without_inertial(xml)))
    b = explicit.body("object").id
    np.testing.assert_allclose(_body_inertia(explicit, b), _body_inertia(derived, b), rtol=2e-3, atol=1e-8)
    if kind == "irregular":  # a sliver: the slab overstates the inertia about its long axis
        slabbed = mujoco.MjModel.from_xml_string(slab[i].xml)
        assert np.linalg.eigvalsh(_body_inertia(slabbed, b))[0] > 2 * np.linalg.eigvalsh(_body_inertia(derived, b))[0]


def test_train_slivers_inertia_draws_train_slivers_shapes():
    a, b = shapes.generate("train-slivers", 30, 0), shapes.generate("train-slivers-inertia", 30, 0)
    assert [{**x.params, "inertia": "footprint"} for x in a] == [y.params for y in b]
    assert ([_without_inertial(x.xml).replace("train-slivers", "F") for x in a]
            == [_without_inertial(y.xml).replace("train-slivers-inertia", "F") for y in b])


def test_the_inertia_evaluation_set_is_the_evaluation_set_with_only_the_inertia_changed():
    import pathlib
    objects = pathlib.Path(__file__).parents[1] / "mjcf/objects"
    drawn = shapes.generate("eval-inertia", 10, 1, prefix="eval")
    assert sorted(p.stem for p in (objects / "eval_set_inertia").glob("*.xml")) == [s.name for s in drawn]
    index = json.loads((objects / "eval_set_inertia" / "shapes.json").read_text())
    assert index == json.loads(json.dumps(shapes._index(drawn)))
    for s, base in zip(drawn, shapes.generate("eval", 10, 1)):
        assert s.name == base.name and s.params == {**base.params, "inertia": "footprint"}
        assert (objects / "eval_set_inertia" / f"{s.name}.xml").read_text() == s.xml, s.name
        assert "fullinertia" in s.xml and "diaginertia" in base.xml
        assert _without_inertial(s.xml) == _without_inertial(base.xml)  # geoms alike
        pos = lambda x: x[x.index("<inertial"):x.index("inertia=", x.index("<inertial"))]  # noqa: E731
        assert pos(s.xml).replace("full", "") == pos(base.xml).replace("diag", "")  # CoM and mass alike


def test_generating_one_draw_with_the_other_inertia_into_a_set_needs_overwrite(tmp_path, capsys):
    assert shapes.main(["--family", "eval", "--count", "2", "--seed", "1", "--out", str(tmp_path), "--no-check"]) == 0
    capsys.readouterr()
    args = ["--family", "eval-inertia", "--count", "2", "--seed", "1", "--prefix", "eval", "--out", str(tmp_path),
            "--no-check"]
    assert shapes.main(args) == 2
    assert "holds other shapes" in capsys.readouterr().err
    assert "diaginertia" in (tmp_path / "eval00_box.xml").read_text()
