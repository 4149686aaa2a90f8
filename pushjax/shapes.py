"""Procedural pushing objects: prisms beyond the paper's five, as object files any pushjax
command loads (``--object FILE`` / ``--object-xml FILE``).

Kinds (every object 4 cm tall, standing on the table, body origin at the footprint's centre):

* ``box``: rectangular boxes of varied aspect ratio and footprint area;
* ``polygon``: regular convex polygons (3-8 sides), a convex mesh prism;
* ``irregular``: convex polygons from the convex hull of jittered points on a circle;
* ``L`` / ``T``: compounds of two / three boxes on one body (non-convex outlines);
* each with its centre of mass moved off the geometric centre by up to ``com_offset_m`` in
  the table plane (an explicit ``<inertial>``: the pusher feels the offset, the task's d1 / d2
  and the observation use the CoM, as the paper does). The offset is about the footprint's
  centre (an L's or a T's bounding square, a polygon's mean corner), so a thin L's CoM can lie
  in its notch, outside the material; ``shapes.json`` records ``com_in_material`` per shape.

Families (``FAMILIES``): ``train`` draws from moderate ranges; ``train-stratified`` from the same
ranges, each kind's sizes spread over them (``ShapeFamily.stratified``); ``train-stable`` is
``train-stratified`` with every shape that topples (its CoM within ``min_com_margin_m`` of its
footprint's edge: irregular slivers) drawn again, the recommended one; ``train-broad`` is
stratified with the same tipping limit from broader ranges still inside eval's (every size range,
the CoM offset and the jitter; L's and T's longer and thinner); ``train-slivers`` is
``train-broad``'s ranges with irregulars squashed across (``irregular_squash``) into narrow
slivers that may topple (tipping limit 2 mm), ``train-slivers-inertia`` the same shapes with
each one's own inertia (``footprint_inertia``) instead of the square slab's of its size that the
other families give; ``eval`` from wider ones (longer, thinner, more sides, larger CoM offsets)
with another seed, so an evaluation set is never a training draw; ``eval-inertia`` eval's shapes
with their own inertia; ``mjcf/objects/eval_set`` is ``eval`` seed 1 (``mjcf/objects/eval_set_inertia``
the same shapes from ``eval-inertia``), ``mjcf/objects/val_set`` (a
validation set for choosing checkpoints, so that the evaluation set stays unseen) ``eval`` seed 3
named ``val``, ``mjcf/objects/val_large`` a larger one (20 shapes: four L's, four T's) ``eval`` seed 5
named ``vl``. ``shapes.json`` also records each footprint's smallest width (``min_width_m``)
and tipping margin (``com_margin_m``). Round objects are many-sided meshes: MJX has no
cylinder-box collision.

  python -m pushjax.shapes --family eval --count 12 --seed 1 --out runs/shapes_eval
"""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import sys
from dataclasses import dataclass

import numpy as np

from pushjax.atomic import atomic_write
from pushjax.errors import PushjaxError

HALF_HEIGHT_M = 0.02        # every object 4 cm tall (as mjcf/objects/generate.py)
NOMINAL_MASS_KG = 0.35      # Table 1's middle; environments redraw it per episode
FRICTION = "0.75 0.005 0.0001"
KINDS = ("box", "polygon", "irregular", "L", "T")


class ShapeFamilyError(PushjaxError, ValueError):
    """An unknown family or kind, or a shape that cannot be built; the message says which."""


@dataclass(frozen=True)
class ShapeFamily:
    """Parameter ranges of one family (lengths in m)."""

    kinds: tuple[str, ...]
    box_aspect: tuple[float, float]          # long side / short side
    footprint_area_m2: tuple[float, float]
    polygon_sides: tuple[int, int]           # inclusive
    polygon_radius_m: tuple[float, float]    # circumradius
    irregular_jitter: float                  # radial jitter, fraction of the radius
    arm_length_m: tuple[float, float]        # L / T arms
    arm_width_m: tuple[float, float]
    com_offset_m: float                      # largest CoM offset from the centre, each axis
    # Stratified sizes: the j-th of a family's n shapes of one kind draws its main size from the
    # j-th of n equal slices of the range (box aspect, polygon radius, L/T arm length; an L/T's
    # width from the slices in reverse, so the longest arms are the thinnest). A ten-shape family
    # then spans each range instead of leaving it to the seed: its two L's are one squat and one
    # long and thin, with a notch the pusher fits into, whose CoM usually lies in it (~84 % of
    # seeds; in family seed 0 it lies 0.2 mm inside the inner corner). An unstratified draw of
    # seed 0 had two squat L's, and its policy failed every L with such a notch (NOTES.md).
    stratified: bool = False
    # Least tipping margin allowed (m; ``shapes.json``'s ``com_margin_m``: the distance from the
    # CoM to the nearest edge of the footprint's convex hull, the support polygon; negative when
    # the CoM lies outside it and the object falls over untouched). A draw below it is drawn again
    # from its own stream, so the family's other shapes stay as without the limit. Only irregular
    # polygons (the hull of points at random angles: slivers) come this close. Measured with the
    # scripted pusher (NOTES.md, twelfth session): margins -3.9 / 0.7 mm (0.6 / 1.8 cm wide) ->
    # toppled in 100 / 95 % of episodes (success 0.00 / 0.20); eval02_irregular, 4.6 mm -> 10 %
    # (success 1.00). 0: no limit.
    min_com_margin_m: float = 0.0
    # Irregular polygons squashed across: the footprint's y scaled by a factor drawn from this
    # range (before the hull is centred and the CoM offset drawn), so that a family holds narrow
    # irregulars (slivers) on purpose, not only by the rare clustering of random angles. (1, 1):
    # no squash and no draw, so the families without it keep their shapes.
    irregular_squash: tuple[float, float] = (1.0, 1.0)
    # The inertia tensor: False, a square slab of the shape's size (side 2 x its half extent: a
    # polygon's circumradius, a box's long half side, an L's / T's half arm; the object's 4 cm
    # height; every family before the twenty-fifth session, kept so that their files stay as they
    # were); True, the uniform prism of the actual footprint (``prism_inertia``) about its
    # centroid, off-diagonal terms included (``fullinertia``), though the CoM sits at the drawn
    # offset (a non-uniform density this does not model). Neither moves the drawn shapes.
    footprint_inertia: bool = False
    # The family's random stream (np.random.default_rng([seed, stream])): fixed per family, so
    # that adding a family never changes another's shapes (earlier runs name them). train-stable
    # shares train-stratified's on purpose: the same shapes, less the ones that topple; so do
    # train-slivers-inertia train-slivers' and eval-inertia eval's: the same shapes, each with its
    # own inertia.
    stream: int = 0


_TRAIN = ShapeFamily(kinds=KINDS, box_aspect=(1.0, 2.0), footprint_area_m2=(0.0025, 0.0045),
                     polygon_sides=(3, 7), polygon_radius_m=(0.03, 0.045), irregular_jitter=0.2,
                     arm_length_m=(0.05, 0.08), arm_width_m=(0.025, 0.035), com_offset_m=0.01, stream=1)
_SLIVERS = ShapeFamily(kinds=KINDS, box_aspect=(1.0, 2.75), footprint_area_m2=(0.0022, 0.0055),
                       polygon_sides=(3, 7), polygon_radius_m=(0.029, 0.048), irregular_jitter=0.25,
                       arm_length_m=(0.05, 0.095), arm_width_m=(0.023, 0.038), com_offset_m=0.0125,
                       stratified=True, stream=4, min_com_margin_m=0.002, irregular_squash=(0.4, 1.0))
_EVAL = ShapeFamily(kinds=KINDS, box_aspect=(1.0, 3.0), footprint_area_m2=(0.002, 0.006),
                    polygon_sides=(3, 8), polygon_radius_m=(0.028, 0.05), irregular_jitter=0.3,
                    arm_length_m=(0.05, 0.10), arm_width_m=(0.022, 0.04), com_offset_m=0.015, stream=0)
FAMILIES = {
    "train": _TRAIN,
    # The train ranges, stratified (``train`` is kept as it was, so that earlier runs and
    # checkpoints, whose configuration names it, still mean the same shapes).
    "train-stratified": dataclasses.replace(_TRAIN, stratified=True, stream=2),
    # train-stratified without the shapes that topple (tipping margin < 5 mm drawn again): the
    # recommended training family.
    "train-stable": dataclasses.replace(_TRAIN, stratified=True, stream=2, min_com_margin_m=0.005),
    # Broader training ranges, each inside eval's (eval is wider at both ends, except the lower
    # ends of box aspect, polygon sides and arm length, which match): L / T arms to 9.5 cm and
    # widths to 2.3 cm, where eval reaches 10 cm and 2.2 cm; box aspect, footprint area, polygon
    # radius, jitter and CoM offset broadened too. Added in the eighteenth session (2026-12-17)
    # after policies trained on train-stable (arms to 8 cm, widths to 2.5 cm) forgot the
    # evaluation set's L's (NOTES.md). It still contains neither: eval03_L's arms are 9.9 cm (3.9
    # cm wide), eval08_L is 2.2 cm wide (6.4 cm arms), and stratification pairs the longest arms
    # with the thinnest widths, so it draws no long-and-wide or short-and-thin L. Stratified,
    # with train-stable's tipping limit; its own stream.
    "train-broad": ShapeFamily(kinds=KINDS, box_aspect=(1.0, 2.75), footprint_area_m2=(0.0022, 0.0055),
                               polygon_sides=(3, 7), polygon_radius_m=(0.029, 0.048), irregular_jitter=0.25,
                               arm_length_m=(0.05, 0.095), arm_width_m=(0.023, 0.038), com_offset_m=0.0125,
                               stratified=True, stream=3, min_com_margin_m=0.005),
    # train-broad's ranges with narrow irregulars on purpose (y squashed by 0.4-1.0; over 200
    # seeds x 30 shapes the irregulars are 0.8-9.0 cm wide, median 3.6 cm; seed 0: 2.3-5.3 cm, two
    # of six under 3.5 cm with margins under 5 mm, like eval02_irregular's 2.3 cm / 4.6 mm), whose
    # CoM may come within 2 mm of the footprint's edge, so that they topple when pushed the wrong
    # way; draws that would fall over untouched (CoM outside the hull) or closer than 2 mm are
    # drawn again. Added in the twenty-fourth session (2026-12-18): train-broad's irregulars (seed
    # 0, 30 shapes) are all >= 4.0 cm wide with >= 9.0 mm margins, and eval02_irregular (the lowest
    # evaluation shape of every family policy, toppled in ~12 % of episodes) is neither. Its
    # inertia is the unsquashed slab's (``_inertial``, as every shape's without
    # ``footprint_inertia``): for seed 0's narrowest draws 3.5-4.2x the mesh's about the long axis
    # (eval02_irregular: 2.5x), so a topple starts slower than a real sliver's. Its own stream.
    "train-slivers": _SLIVERS,
    # train-slivers' shapes exactly (its stream, so the same footprints and CoM offsets; only the
    # names' prefix differs) with each one's own inertia (``footprint_inertia``: the uniform prism
    # of its footprint) instead of the slab's of its size. Added in the twenty-fifth session
    # (2026-12-18): the slab overstates a narrow sliver's smallest principal inertia (over 200
    # seeds x 30 shapes, irregulars under 3.5 cm wide: 2.0-8.0x, median 3.3x), so in train-slivers
    # a topple starts slower than a real one's; it overstates every kind's yaw inertia too (seed
    # 0: boxes 1.2-1.7x, polygons 1.5-2.7x, irregulars 1.6-3.3x, L's / T's 1.0-1.2x), so a
    # comparison of the two families mixes tipping with turning.
    "train-slivers-inertia": dataclasses.replace(_SLIVERS, footprint_inertia=True),
    "eval": _EVAL,
    # The evaluation family's shapes with each one's own inertia (``footprint_inertia``; eval's
    # stream, so the same footprints and CoM offsets): ``mjcf/objects/eval_set_inertia`` is its
    # seed 1 named ``eval``, the evaluation set with only the inertia changed (same object names,
    # so that bench/paired_success.py pairs one policy's episodes on both). Twenty-fifth session.
    "eval-inertia": dataclasses.replace(_EVAL, footprint_inertia=True),
}
# Not meant to be trained on (nothing refuses it: a diagnostic run may); every training family's
# ranges lie inside theirs (tests/test_shapes.py).
EVALUATION_FAMILIES = ("eval", "eval-inertia")


@dataclass(frozen=True)
class Shape:
    name: str
    kind: str
    xml: str
    params: dict


def family(name: str) -> ShapeFamily:
    if name not in FAMILIES:
        raise ShapeFamilyError(f"unknown object family {name!r}; choose one of {', '.join(FAMILIES)}")
    return FAMILIES[name]


def prism_inertia(pieces: list[np.ndarray], mass_kg: float, height_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(centroid (2,) in m, inertia tensor (3, 3) in kg m^2 about it) of a uniform prism of
    ``height_m`` and ``mass_kg`` whose footprint is the union of disjoint convex ``pieces``
    (counter-clockwise corners, body frame, m): the polygon's area moments (Green's theorem),
    shifted to the centroid, plus the prism's m h^2 / 12 about the horizontal axes."""
    area, first, second = 0.0, np.zeros(2), np.zeros(3)  # second: (int x^2, int y^2, int x y) dA
    for xy in pieces:
        x, y = np.asarray(xy, float).T
        x1, y1 = np.roll(x, -1), np.roll(y, -1)
        c = x * y1 - x1 * y
        area += c.sum() / 2
        first += [((x + x1) * c).sum() / 6, ((y + y1) * c).sum() / 6]
        second += [((x * x + x * x1 + x1 * x1) * c).sum() / 12, ((y * y + y * y1 + y1 * y1) * c).sum() / 12,
                   ((x * y1 + 2 * x * y + 2 * x1 * y1 + x1 * y) * c).sum() / 24]
    if area <= 0:
        raise ShapeFamilyError("a footprint without area (or given clockwise) has no inertia")
    cx, cy = first / area
    sxx, syy, sxy = second[0] - area * cx * cx, second[1] - area * cy * cy, second[2] - area * cx * cy
    k, hh = mass_kg / area, mass_kg * height_m ** 2 / 12
    inertia = np.array([[k * syy + hh, -k * sxy, 0.0], [-k * sxy, k * sxx + hh, 0.0], [0.0, 0.0, k * (sxx + syy)]])
    return np.array([cx, cy]), inertia


def _inertial(rng, fam: ShapeFamily, geoms_mass_kg: float, half_extent_m: float,
              pieces: list[np.ndarray]) -> tuple[str, tuple]:
    """An explicit inertial with the CoM offset drawn in the table plane, m = nominal mass.
    Inertia: without ``fam.footprint_inertia``, a square slab of the object's size (side
    2 * half_extent, the object's height); with it, the uniform prism of the footprint
    ``pieces`` about its centroid (``prism_inertia``; the CoM offset is a non-uniform density
    that this does not model)."""
    off = rng.uniform(-fam.com_offset_m, fam.com_offset_m, size=2)
    head = f'<inertial pos="{off[0]:.5f} {off[1]:.5f} 0" mass="{geoms_mass_kg}" '
    if fam.footprint_inertia:
        i = prism_inertia(pieces, geoms_mass_kg, 2 * HALF_HEIGHT_M)[1]
        return (head + f'fullinertia="{i[0, 0]:.4e} {i[1, 1]:.4e} {i[2, 2]:.4e} {i[0, 1]:.4e} 0 0"/>',
                tuple(float(v) for v in off))
    a, h = 2 * half_extent_m, 2 * HALF_HEIGHT_M
    ixx = geoms_mass_kg * (a * a + h * h) / 12
    izz = geoms_mass_kg * (2 * a * a) / 12
    return head + f'diaginertia="{ixx:.3e} {ixx:.3e} {izz:.3e}"/>', tuple(float(v) for v in off)


def _body(name: str, inertial: str, geoms: str, assets: str = "") -> str:
    asset = f"  <asset>\n{assets}  </asset>\n" if assets else ""
    return (f'<!-- pushjax procedural object {name} (pushjax.shapes). -->\n<mujoco model="{name}">\n{asset}'
            f'  <worldbody>\n    <body name="object" pos="0.5 0.15 {HALF_HEIGHT_M}">\n'
            f'      <freejoint name="object_free"/>\n      {inertial}\n{geoms}    </body>\n  </worldbody>\n</mujoco>\n')


def _box_geom(name: str, hx: float, hy: float, x: float = 0.0, y: float = 0.0) -> str:
    return (f'      <geom name="{name}" type="box" size="{hx:.5f} {hy:.5f} {HALF_HEIGHT_M}" pos="{x:.5f} {y:.5f} 0" '
            f'friction="{FRICTION}" rgba="0.3 0.6 0.9 1"/>\n')


def _prism_mesh(name: str, xy: np.ndarray) -> tuple[str, str]:
    verts = "  ".join(f"{x:.6f} {y:.6f} {z:.6f}" for z in (-HALF_HEIGHT_M, HALF_HEIGHT_M) for x, y in xy)
    asset = f'    <mesh name="{name}_mesh" vertex="{verts}"/>\n'
    geom = f'      <geom name="{name}" type="mesh" mesh="{name}_mesh" friction="{FRICTION}" rgba="0.9 0.6 0.2 1"/>\n'
    return asset, geom


def _rect(hx: float, hy: float, x: float = 0.0, y: float = 0.0) -> np.ndarray:
    """Counter-clockwise corners of a box geom's footprint (body frame, m)."""
    return np.array([[x - hx, y - hy], [x + hx, y - hy], [x + hx, y + hy], [x - hx, y + hy]])


def _com_in_material(com_xy, pieces: list[np.ndarray]) -> bool:
    """Whether the CoM (body frame, m) lies in one of the footprint's convex pieces (counter-
    clockwise corners). An L whose arms are thin enough has its CoM in the notch: the pusher can
    then reach the CoM without touching the object, which no convex object allows."""
    p = np.asarray(com_xy, float)
    for xy in pieces:
        edge, rel = np.roll(xy, -1, axis=0) - xy, p - xy
        if np.all(edge[:, 0] * rel[:, 1] - edge[:, 1] * rel[:, 0] >= -1e-12):
            return True
    return False


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (h, 2) of points (n, 2) (Andrew's monotone chain)."""
    pts = sorted(map(tuple, points))
    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _hull_edges(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(corners, unit inward normals of the edges leaving them) of the convex hull of ``xy``;
    empty when the points span no area."""
    hull = convex_hull_2d(np.asarray(xy, float))
    if len(hull) < 3:
        return np.zeros((0, 2)), np.zeros((0, 2))
    edges = np.roll(hull, -1, axis=0) - hull  # counter-clockwise: the inside is on the left
    return hull, np.stack([-edges[:, 1], edges[:, 0]], axis=1) / np.linalg.norm(edges, axis=1, keepdims=True)


def min_width(xy: np.ndarray) -> float:
    """Smallest width (m) of the convex hull of points ``xy``: the least distance between two
    parallel lines enclosing them (attained with one line along a hull edge)."""
    hull, inward = _hull_edges(xy)
    if not len(hull):
        return 0.0
    return float(np.min(np.einsum("ekd,ed->ek", hull[None, :, :] - hull[:, None, :], inward).max(axis=1)))


def com_margin(xy: np.ndarray, com_xy) -> float:
    """Tipping margin (m): the distance from ``com_xy`` to the nearest edge of the convex hull of
    the footprint points ``xy``, positive inside, negative outside (the object falls over)."""
    hull, inward = _hull_edges(xy)
    if not len(hull):
        return -math.inf
    return float(np.min(np.einsum("ed,ed->e", np.asarray(com_xy, float)[None, :] - hull, inward)))


def _footprint_params(pieces: list[np.ndarray], off) -> dict:
    """shapes.json's footprint entries: CoM in the material, smallest width, tipping margin."""
    allpts = np.concatenate(pieces)
    return {"com_in_material": _com_in_material(off, pieces), "min_width_m": min_width(allpts),
            "com_margin_m": com_margin(allpts, off)}


def _slice(r: tuple[float, float], j: int, n: int) -> tuple[float, float]:
    """The j-th of n equal slices of the range r."""
    if n == 1:
        return r
    lo, hi = r
    return lo + (hi - lo) * j / n, lo + (hi - lo) * (j + 1) / n


def _shared_params(fam: ShapeFamily, pieces: list[np.ndarray], off) -> dict:
    """shapes.json's entries every kind has: the CoM offset, the footprint's (``_footprint_params``)
    and the inertia model, recorded only where it is not the slab (so the families without
    ``footprint_inertia`` keep their files as they were; it also tells the two sets of one draw
    apart when ``python -m pushjax.shapes`` checks an --out that holds other shapes)."""
    return {"com_offset_m": off, **_footprint_params(pieces, off),
            **({"inertia": "footprint"} if fam.footprint_inertia else {})}


def make_shape(kind: str, rng: np.random.Generator, fam: ShapeFamily, name: str,
               stratum: tuple[int, int] = (0, 1)) -> Shape:
    """One object of ``kind`` drawn from ``fam``; ``stratum = (j, n)``: the j-th of n shapes of
    this kind in a stratified family (``ShapeFamily.stratified``), whose main size comes from the
    j-th slice of its range."""
    u = lambda r: float(rng.uniform(*r))  # noqa: E731
    j, n_kind = stratum
    main = lambda r: _slice(r, j, n_kind)              # noqa: E731
    rev = lambda r: _slice(r, n_kind - 1 - j, n_kind)  # noqa: E731
    if kind == "box":
        aspect, area = u(main(fam.box_aspect)), u(fam.footprint_area_m2)
        short = math.sqrt(area / aspect)
        hx, hy = aspect * short / 2, short / 2
        pieces = [_rect(hx, hy)]
        inertial, off = _inertial(rng, fam, NOMINAL_MASS_KG, max(hx, hy), pieces)
        return Shape(name, kind, _body(name, inertial, _box_geom(name, hx, hy)),
                     {"size_m": [2 * hx, 2 * hy], **_shared_params(fam, pieces, off)})
    if kind in ("polygon", "irregular"):
        n = int(rng.integers(fam.polygon_sides[0], fam.polygon_sides[1] + 1))
        radius = u(main(fam.polygon_radius_m))
        phase = float(rng.uniform(0, 2 * math.pi))
        ang = phase + 2 * math.pi * np.arange(n) / n
        r = np.full(n, radius)
        if kind == "irregular":
            n = max(n, 5)
            ang = np.sort(rng.uniform(0, 2 * math.pi, n))
            r = radius * (1 + rng.uniform(-fam.irregular_jitter, fam.irregular_jitter, n))
        pts = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
        squash = None
        if kind == "irregular" and fam.irregular_squash != (1.0, 1.0):
            squash = u(fam.irregular_squash)
            pts[:, 1] *= squash
        xy = convex_hull_2d(pts)
        xy = xy - xy.mean(axis=0)  # centred footprint
        if len(xy) < 3:
            raise ShapeFamilyError(f"{name}: the drawn polygon is degenerate")
        asset, geom = _prism_mesh(name, xy)
        inertial, off = _inertial(rng, fam, NOMINAL_MASS_KG, radius, [xy])
        params = {"vertices": len(xy), "radius_m": radius, **_shared_params(fam, [xy], off)}
        if squash is not None:
            params["squash"] = squash
        return Shape(name, kind, _body(name, inertial, geom, asset), params)
    if kind in ("L", "T"):
        length, width = u(main(fam.arm_length_m)), u(rev(fam.arm_width_m))
        hw, hl = width / 2, length / 2
        if kind == "L":  # a bar along x and a bar along y sharing the corner square
            boxes = ((hl, hw, 0.0, -hl + hw), (hw, hl - hw, -hl + hw, hw))
        else:            # a bar along x at the top and a stem down from its middle
            boxes = ((hl, hw, 0.0, hl - hw), (hw, hl - hw, 0.0, -hw))
        geoms = "".join(_box_geom(f"{name}_{part}", *b) for part, b in zip("ab", boxes))
        pieces = [_rect(*b) for b in boxes]
        inertial, off = _inertial(rng, fam, NOMINAL_MASS_KG, hl, pieces)
        return Shape(name, kind, _body(name, inertial, geoms),
                     {"arm_m": length, "width_m": width, **_shared_params(fam, pieces, off)})
    raise ShapeFamilyError(f"unknown shape kind {kind!r}; choose one of {', '.join(KINDS)}")


MAX_REDRAWS = 100  # redraws of one shape before a family's min_com_margin_m is declared unreachable


def generate(family_name: str, count: int, seed: int, prefix: str | None = None) -> list[Shape]:
    """``count`` shapes of a family, cycling through its kinds; the same seed gives the same set.
    A shape whose tipping margin is below ``min_com_margin_m`` is drawn again from its own
    stream (``[seed, stream, index, attempt]``), so the other shapes do not move. Names are
    ``<prefix><index>_<kind>`` (prefix: the family's name unless given; it does not change
    the draw)."""
    fam = family(family_name)
    rng = np.random.default_rng([seed, fam.stream])
    kinds = [fam.kinds[i % len(fam.kinds)] for i in range(count)]
    strata = [(kinds[:i].count(k), kinds.count(k)) if fam.stratified else (0, 1) for i, k in enumerate(kinds)]
    out = []
    for i, k in enumerate(kinds):
        name = f"{family_name if prefix is None else prefix}{i:02d}_{k}"
        shape = make_shape(k, rng, fam, name, strata[i])
        attempt = 0
        while fam.min_com_margin_m > 0 and shape.params["com_margin_m"] < fam.min_com_margin_m:
            attempt += 1
            if attempt > MAX_REDRAWS:
                raise ShapeFamilyError(f"{name}: none of {MAX_REDRAWS + 1} draws has its CoM at least "
                                       f"{fam.min_com_margin_m * 1000:.1f} mm inside its footprint; lower the "
                                       "family's min_com_margin_m")
            shape = make_shape(k, np.random.default_rng([seed, fam.stream, i, attempt]), fam, name, strata[i])
        out.append(shape)
    return out


def _index(shapes: list[Shape]) -> dict:
    """``shapes.json``'s content: each shape's kind and parameters by name."""
    return {s.name: {"kind": s.kind, **s.params} for s in shapes}


def _read_index(path: pathlib.Path):
    """An existing ``shapes.json`` (None when it is not JSON), to compare with ``_index(shapes)``
    through JSON: the same shapes, not only the same names (names repeat across seeds)."""
    try:
        return json.loads(path.read_text())
    except ValueError:
        return None


def write(shapes: list[Shape], out: pathlib.Path) -> list[pathlib.Path]:
    """One ``NAME.xml`` per shape and ``shapes.json`` (kind and parameters) in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    files = {out / f"{s.name}.xml": s.xml for s in shapes}
    files[out / "shapes.json"] = json.dumps(_index(shapes), indent=2)
    for path, text in files.items():  # atomic, and only when changed: parallel runs share the cache
        if not (path.is_file() and path.read_text() == text):
            atomic_write(path, text.encode())
    return list(files)[:-1]


def family_files(family_name: str, count: int, seed: int) -> list[pathlib.Path]:
    """The object files of ``generate(family_name, count, seed)``, written once to
    ``~/.cache/pushjax/shapes/<family>-s<seed>-n<count>`` (a temporary directory if that is not
    writable); the same arguments give the same files."""
    import os  # noqa: PLC0415
    import tempfile  # noqa: PLC0415

    shapes = generate(family_name, count, seed)
    base = pathlib.Path(os.environ.get("PUSHJAX_SHAPES_DIR", pathlib.Path.home() / ".cache" / "pushjax" / "shapes"))
    out = base / f"{family_name}-s{seed}-n{count}"
    try:
        return write(shapes, out)
    except OSError:
        return write(shapes, pathlib.Path(tempfile.mkdtemp(prefix="pushjax-shapes-")))


MAX_COUNT = 10_000  # shapes one command generates (a family scene of more would not compile anyway)


def main(argv=None) -> int:
    import argparse  # noqa: PLC0415

    from pushjax.cli_args import EXIT_USAGE, Parser, add_out, add_seed  # noqa: PLC0415
    p = Parser(prog="python -m pushjax.shapes", description=__doc__.split("\n\n")[0],
               epilog="example: python -m pushjax.shapes --family eval --count 12 --seed 1 --out runs/shapes_eval",
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--family", default="eval", choices=tuple(FAMILIES), help="shape family (default eval)")
    p.add_argument("--count", type=int, default=10, help=f"shapes to generate, 1-{MAX_COUNT:,} (default 10)")
    add_seed(p, what="the shapes' parameters", default=1)
    add_out(p, what="directory for the object files", required=True)
    p.add_argument("--prefix", help="object names <PREFIX><index>_<kind> (default: the family's name; "
                   "the shapes are the same), e.g. val for a validation set")
    p.add_argument("--overwrite", action="store_true", help="replace another set of shapes already in --out")
    p.add_argument("--no-check", action="store_true", help="skip compiling each shape with the arena")
    args = p.parse_args(argv)
    try:
        if not 1 <= args.count <= MAX_COUNT:
            raise ShapeFamilyError(f"--count must be in [1, {MAX_COUNT:,}], got {args.count}")
        if args.out.exists() and not args.out.is_dir():
            raise ShapeFamilyError(f"--out {args.out} is a file; give a directory for the object files")
        if args.prefix is not None and not (args.prefix.isidentifier() and args.prefix.isascii()):
            raise ShapeFamilyError(f"--prefix must be letters, digits and underscores (not first a digit), "
                                   f"got {args.prefix!r}")
        shapes = generate(args.family, args.count, args.seed, prefix=args.prefix)
        index = args.out / "shapes.json"
        if index.is_file() and not args.overwrite and _read_index(index) != json.loads(json.dumps(_index(shapes))):
            raise ShapeFamilyError(f"--out {args.out} holds other shapes (its shapes.json); pass --overwrite or "
                                   "another --out")
        paths = write(shapes, args.out)
        if not args.no_check:
            from pushjax.scene import ObjectFileError, build_scene  # noqa: PLC0415
            for path in paths:
                try:
                    build_scene(str(path))
                except ObjectFileError as exc:
                    raise ShapeFamilyError(f"generated {path.name} does not load: {exc}") from None
    except ShapeFamilyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except (OSError, ValueError) as exc:  # an unwritable --out, an unreadable shapes.json
        print(f"error: --out {args.out}: {getattr(exc, 'strerror', None) or exc}; choose another --out",
              file=sys.stderr)
        return EXIT_USAGE
    print(f"{len(paths)} objects in {args.out} (index: {args.out / 'shapes.json'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
