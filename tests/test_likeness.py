"""The likeness strokes: hair along its flow, a beard only on a bearded face, glasses only when worn, within the budget."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from robocodraw.contours.etf import TangentField
from robocodraw.errors import RobocodrawError
from robocodraw.evaluation.attributes import auc, with_glasses
from robocodraw.parts import FlowConfig, LikenessConfig, face_zones, flow_strokes
from robocodraw.parts.budget import price
from robocodraw.strokes.extract import polyline_length

EXAMPLE = Path(__file__).resolve().parent.parent / "src/robocodraw/data/examples/photo.jpg"


@pytest.fixture(scope="module")
def face():
    from robocodraw.face import align_face
    from robocodraw.images import load_rgb

    return align_face(load_rgb(EXAMPLE))


def _likeness(face, config=LikenessConfig()):
    from robocodraw.pipeline.sketch import sketch_likeness

    return sketch_likeness(face, likeness_config=config)


def _inside(strokes, zone, share=0.8):
    from robocodraw.parts.likeness import _at, _samples

    return all(_at(zone, _samples(s)).mean() >= share for s in strokes)


def test_streamlines_follow_the_field_evenly_spaced():
    height, width = 60, 120
    angle = np.full((height, width), np.radians(20.0), np.float32)  # a straight flow at 20 degrees
    field = TangentField(np.cos(angle), np.sin(angle), np.ones((height, width), np.float32))
    region = np.zeros((height, width), bool)
    region[5:55, 5:115] = True
    strokes = flow_strokes(field, region, FlowConfig(spacing=6.0, separation=4.0))
    assert len(strokes) >= 5
    for stroke in strokes:
        direction = stroke[-1] - stroke[0]
        assert abs(np.degrees(np.arctan2(direction[1], direction[0])) % 180 - 20.0) < 3.0
        assert region[np.round(stroke[:, 1]).astype(int), np.round(stroke[:, 0]).astype(int)].all()
        assert polyline_length(stroke) >= 14.0
    lengths = [polyline_length(s) for s in strokes]
    assert lengths[0] == max(lengths)  # longest first
    # neighbours keep their distance: no point of one lies within 3 px of another stroke
    for i, a in enumerate(strokes):
        for b in strokes[i + 1 :]:
            gaps = np.linalg.norm(a[:, None] - b[None, :], axis=2)
            assert gaps.min() >= 3.0


def test_dark_hair_gets_strokes_along_it_and_a_bald_head_none(face):
    zones = face_zones(face.mesh, face.person)
    _, _, likeness = _likeness(face)
    hair = [s for s, p in zip(likeness.strokes, likeness.parts) if p in ("hair", "hair-flow")]
    assert len(hair) >= 3 and sum(polyline_length(s) for s in hair) >= 400
    assert _inside(hair, cv2.dilate(zones.hair.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool), 0.6)
    # The same photo with its hair painted the colour of the forehead: a bald head, no hair strokes.
    skin = float(np.median(face.image[zones.skin]))
    bald = face.image.copy()
    bald[zones.hair] = int(skin)
    _, _, bald_likeness = _likeness(replace(face, image=bald))
    assert "hair-flow" not in bald_likeness.parts
    assert bald_likeness.parts.count("hair") <= 1


def test_no_beard_on_a_shaven_face_and_a_beard_where_one_grows(face):
    zones = face_zones(face.mesh, face.person)
    _, _, shaven = _likeness(face)
    assert shaven.beard < LikenessConfig().beard_contrast and "beard" not in shaven.parts
    rng = np.random.default_rng(0)
    bearded = face.image.astype(np.float32)
    grow = zones.beard & ~zones.mouth
    bearded[grow] = bearded[grow] * 0.55 + rng.normal(0, 28, grow.sum())  # dark, coarse hair below the nose
    _, _, likeness = _likeness(replace(face, image=np.clip(bearded, 0, 255).astype(np.uint8)))
    assert likeness.beard_strength == 1.0  # a full beard
    beard = [s for s, p in zip(likeness.strokes, likeness.parts) if p == "beard"]
    assert sum(polyline_length(s) for s in beard) >= 100  # a beard's worth of line, not a dash
    assert _inside(beard, cv2.dilate(zones.beard.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool), 0.6)
    # the beard's patch is found where the hair grows, and far less of one on the shaven face (whose
    # beard score is too low for it to be drawn at all)
    from robocodraw.parts.attributes import beard_region

    patch, searched = beard_region(np.clip(bearded, 0, 255).astype(np.uint8), zones, face.mesh)
    assert (patch & grow).sum() >= 0.5 * (grow & searched).sum() and (patch & ~grow).sum() <= 0.2 * patch.sum()
    assert beard_region(face.image, zones, face.mesh)[0].sum() < 0.5 * patch.sum()


def test_a_full_beard_up_the_cheeks_is_still_a_beard(face):
    from robocodraw.parts.attributes import beard_score

    zones = face_zones(face.mesh, face.person)
    rng = np.random.default_rng(0)
    full = face.image.astype(np.float32)
    grow = (zones.beard | zones.cheeks) & ~zones.mouth  # the beard grows up to the eyes: the cheeks are hair too
    full[grow] = full[grow] * 0.55 + rng.normal(0, 28, grow.sum())
    score = beard_score(np.clip(full, 0, 255).astype(np.uint8), face.mesh)
    assert score >= LikenessConfig().beard_full  # its texture against the nose's bridge, the skin left bare
    assert beard_score(face.image, face.mesh) < LikenessConfig().beard_contrast


def test_glasses_are_drawn_only_when_worn(face):
    zones = face_zones(face.mesh, face.person)
    _, _, plain = _likeness(face)
    assert plain.glasses == 0 and "glasses" not in plain.parts
    _, _, worn = _likeness(replace(face, image=with_glasses(face.image, face.mesh)))
    frames = [s for s, p in zip(worn.strokes, worn.parts) if p == "glasses"]
    assert worn.glasses >= 1 and len(frames) >= 2
    assert _inside(frames, cv2.dilate(zones.eyes.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool), 0.5)


def test_thick_frames_are_found_where_the_seed_falls_on_their_rim(face):
    from robocodraw.face import mesh as fm
    from robocodraw.parts.attributes import glasses_score

    def line_image(frames: bool) -> np.ndarray:
        """Each eye's outline, a line under it where the usual seed falls (a thick rim's, or a fold's), and the frames."""
        lines = np.zeros(face.image.shape, np.uint8)
        for eye, (_, lower) in ((fm.EYE_IMAGE_LEFT, fm.LIDS_IMAGE_LEFT), (fm.EYE_IMAGE_RIGHT, fm.LIDS_IMAGE_RIGHT)):
            points = face.mesh.part(eye)
            width, centre = float(np.ptp(points[:, 0])), points.mean(axis=0)
            cv2.polylines(lines, [np.round(points).astype(np.int32)], True, 1, 1)
            rim = int(round(float(face.mesh.points[lower, 1]) + 0.25 * width))
            left, right = int(centre[0] - 0.8 * width), int(centre[0] + 0.8 * width)
            cv2.line(lines, (left + 2, rim), (right - 2, rim), 1, 1)  # under the eye: a rim, or a fold
            if frames:  # the rim's two edges, 3 px apart, all round a lens taller than the eye
                for grow in (0, 3):
                    cv2.rectangle(lines, (left - grow, int(centre[1] - 0.7 * width) - grow), (right + grow, rim + grow), 1, 1)
        return lines.astype(bool)

    assert glasses_score(line_image(frames=True), face.mesh) == 2
    assert glasses_score(line_image(frames=False), face.mesh) == 0  # a fold under a bare eye is no frame


def test_the_drawing_keeps_its_time_budget(face):
    from robocodraw.drawing import Drawing
    from robocodraw.pipeline.sketch import sketch_likeness

    for budget in (24.0, 32.0):
        config = LikenessConfig(budget_s=budget)
        _, drawing, likeness = sketch_likeness(face, likeness_config=config)
        priced = config.start_s + price(drawing.strokes, config.stroke_s, config.pixel_s, config.turn_s)
        assert priced <= budget + 1e-6
        assert likeness.estimate_s == pytest.approx(priced, abs=0.05)
    small = sketch_likeness(face, likeness_config=LikenessConfig(budget_s=24.0))[1]
    large = sketch_likeness(face, likeness_config=LikenessConfig(budget_s=32.0))[1]
    assert len(large) > len(small)
    assert isinstance(large, Drawing)


def test_the_budget_model_follows_the_robot_estimate(face):
    from robocodraw.pipeline.sketch import sketch_likeness
    from robocodraw.planning import DEFAULT_SOLVER, PlanConfig
    from robocodraw.planning.layers import plan_layers
    from robocodraw.robot.board import default_board
    from robocodraw.robot.plan import PlanStrokes
    from robocodraw.robot.program import build_program, estimate_time

    _, drawing, likeness = sketch_likeness(face)
    board = default_board()
    plan = plan_layers(drawing, DEFAULT_SOLVER, config=PlanConfig())
    seconds = estimate_time(build_program(PlanStrokes.from_plan(plan), board), board.motion).total_s
    assert abs(seconds - likeness.estimate_s) < 3.0
    assert seconds <= 40.0


def test_a_matching_sheet_hides_its_key_and_scores_answers(tmp_path):
    from robocodraw.evaluation.matching import score_answers, write_matching_sheet

    drawings = [np.full((32, 32), 40 * i, np.uint8) for i in range(4)]
    photos = [np.full((32, 32), 40 * i + 5, np.uint8) for i in range(4)]
    sheet, key_path = write_matching_sheet(tmp_path, "sheet", drawings, photos, ["a", "b", "c", "d"], seed=3)
    assert sheet.exists() and key_path.exists()
    import json

    key = json.loads(key_path.read_text())["key"]
    assert sorted(key.values()) == ["A", "B", "C", "D"] and list(key) == ["1", "2", "3", "4"]
    answers = tmp_path / "answers.txt"
    answers.write_text("".join(f"{n} {letter.lower()}\n" for n, letter in key.items()))
    assert score_answers(key_path, answers) == (4, 4)
    wrong = {n: ("A" if letter != "A" else "B") for n, letter in key.items()}
    answers.write_text("".join(f"{n} {letter}\n" for n, letter in wrong.items()))
    assert score_answers(key_path, answers)[0] < 4
    answers.write_text("# judge 1\n1 ?\n\n2 A\n")  # comments, blank and unanswered lines are allowed
    assert score_answers(key_path, answers) == (key["2"] == "A", 4)
    for bad, message in (("1 A B\n", "expected 'NUMBER LETTER'"), ("5 A\n", "number 1 to 4"), ("1 Z\n", "letter A to D"),
                         ("1 A\n1 B\n", "answered twice")):
        answers.write_text(bad)
        with pytest.raises(RobocodrawError, match=message):
            score_answers(key_path, answers)
    (tmp_path / "bad.json").write_text("[1, 2]")
    with pytest.raises(RobocodrawError, match="not a matching sheet"):
        score_answers(tmp_path / "bad.json", answers)
    (tmp_path / "empty.json").write_text('{"key": {}}')
    with pytest.raises(RobocodrawError, match="no drawings in it"):
        score_answers(tmp_path / "empty.json", answers)


def test_draw_makes_no_avatar_unless_asked(tmp_path):
    import robocodraw as rcd
    from robocodraw.images import load_rgb
    from robocodraw.pipeline.draw import DrawConfig

    photo = load_rgb(EXAMPLE)
    plain = rcd.draw(photo, config=DrawConfig())
    assert "avatar" not in plain.summary["finished"] and plain.avatar is None
    assert plain.summary["likeness"]["strokes"]
    shaped = rcd.draw(photo, config=DrawConfig(avatar=True))
    assert "avatar" in shaped.summary["finished"] and shaped.avatar is not None


def test_auc_orders_the_attribute():
    assert auc([1, 1, 0, 0], [3.0, 2.0, 1.0, 0.0]) == 1.0
    assert auc([1, 1, 0, 0], [0.0, 1.0, 2.0, 3.0]) == 0.0
    assert auc([1, 0], [1.0, 1.0]) == 0.5
    assert np.isnan(auc([1, 1], [1.0, 2.0]))


def test_auc_interval_is_wide_with_few_positives_and_holds_the_auc():
    from robocodraw.evaluation.attributes import auc_interval

    rng = np.random.default_rng(3)
    labels = [1] * 3 + [0] * 18
    values = list(rng.normal(2.0, 1.0, 3)) + list(rng.normal(0.0, 1.0, 18))
    low, high = auc_interval(labels, values)
    assert low <= auc(labels, values) <= high and high - low > 0.1
    many = [1] * 60 + [0] * 60
    wide_low, wide_high = auc_interval(many, list(rng.normal(2.0, 1.0, 60)) + list(rng.normal(0.0, 1.0, 60)))
    assert wide_high - wide_low < high - low  # more photos, a narrower interval
    assert all(np.isnan(auc_interval([1, 1], [1.0, 2.0])))


def test_shading_hatches_dark_clothes_and_nothing_else(face):
    from robocodraw.drawing import Layer
    from robocodraw.pipeline.sketch import sketch_likeness

    zones = face_zones(face.mesh, face.person)
    dark = face.image.copy()
    dark[zones.clothes] = 40  # a dark jumper
    dressed = replace(face, image=dark)
    _, plain, _ = sketch_likeness(dressed)
    _, shaded, _ = sketch_likeness(dressed, shading=True)
    hatching = [s for s, layer in zip(shaded.strokes, shaded.layers) if layer == int(Layer.SHADING)]
    assert int(Layer.SHADING) not in plain.layers
    assert len(hatching) >= 5
    assert _inside(hatching, cv2.dilate(zones.clothes.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool), 0.95)
    _, light, _ = sketch_likeness(face, shading=True)  # the photo's own white top: nothing to hatch
    assert int(Layer.SHADING) not in light.layers


def test_hair_strokes_join_pen_down_only_across_the_hair():
    from robocodraw.parts.budget import Candidate, chained

    a = Candidate(np.array([[10.0, 10.0], [40.0, 10.0]]), "hair", 60.0)
    b = Candidate(np.array([[45.0, 12.0], [80.0, 12.0]]), "hair-flow", 70.0)
    hair = np.zeros((30, 100), bool)
    hair[5:20, 5:95] = True
    joined = chained([a, b], hair, reach=8.0)
    assert len(joined) == 1 and joined[0].part == "hair-flow" and joined[0].score == 130.0
    assert polyline_length(joined[0].points) == pytest.approx(30 + np.hypot(5, 2) + 35)
    gap = hair.copy()
    gap[:, 41:45] = False  # skin between them: no pen-down join across it
    assert len(chained([a, b], gap, reach=8.0)) == 2
    assert len(chained([a, b], hair, reach=3.0)) == 2


def test_beard_strength_grows_from_stubble_to_a_full_beard():
    from robocodraw.parts.likeness import beard_strength

    config = LikenessConfig()
    scores = np.linspace(1.0, 4.5, 15)
    strengths = [beard_strength(s, False, config) for s in scores]
    assert strengths[0] == 0.0 and strengths[-1] == 1.0 and np.all(np.diff(strengths) >= 0)
    assert beard_strength(config.beard_contrast, False, config) == 0.0
    assert 0 < beard_strength(config.beard_contrast + 0.3, False, config) < 1
    # an open mouth asks for more texture before a beard is drawn
    assert beard_strength(config.beard_contrast + 0.3, True, config) == 0.0
    assert beard_strength(4.0, False, LikenessConfig(facial_hair=False)) == 0.0


def test_curly_hair_gets_a_scalloped_outline_and_straight_hair_none(face):
    from robocodraw.parts import LIKENESS_PARTS, draw_parts
    from robocodraw.parts.attributes import CURL_DARK_SHARE, CURLY_COHERENCE, dark_hair_share, hair_coherence
    from robocodraw.parts.curls import curl_hair_outline, scalloped
    from robocodraw.pipeline.sketch import sketch_image
    from robocodraw.strokes.render import stroke_mask

    zones = face_zones(face.mesh, face.person)
    assert hair_coherence(face.image, zones.hair) > CURLY_COHERENCE  # the sample's waves are combed one way at the top
    _, _, wavy = _likeness(face)
    # the same head with tight dark curls: small black rings all over dark hair
    rng = np.random.default_rng(1)
    curls = np.full(face.image.shape, 90, np.uint8)
    for x, y in rng.uniform(0, face.image.shape[0], (900, 2)).astype(int):
        cv2.circle(curls, (int(x), int(y)), int(rng.integers(2, 4)), 10, 1)
    curly = face.image.copy()
    curly[zones.hair] = curls[zones.hair]
    _, _, likeness = _likeness(replace(face, image=curly))
    assert wavy.hair_coherence > CURLY_COHERENCE > likeness.hair_coherence
    parts = draw_parts(None, sketch_image(curly)[0], replace(face, image=curly), LIKENESS_PARTS)
    curled, _ = curl_hair_outline(parts.drawing.strokes, parts.parts, replace(face, image=curly), zones)
    unchanged, _ = curl_hair_outline(parts.drawing.strokes, parts.parts, face, zones)
    assert unchanged is parts.drawing.strokes and "hair" in parts.parts  # not curly: the same strokes
    # the same rings pale on white (thin white hair on a light background turns every way, as curls
    # do): lighter than the skin, it is not drawn as curls
    white = face.image.copy()
    white[zones.hair] = np.where(curls[zones.hair] < 50, 0.95 * np.median(face.image[zones.skin]), 250)
    assert dark_hair_share(white, zones.hair, zones.skin) < CURL_DARK_SHARE < dark_hair_share(curly, zones.hair, zones.skin)
    flat, coherence = curl_hair_outline(parts.drawing.strokes, parts.parts, replace(face, image=white), zones)
    assert coherence < CURLY_COHERENCE and flat is parts.drawing.strokes
    for before, after, part in zip(parts.drawing.strokes, curled, parts.parts):
        if part == "hair":
            assert price([after], 0, 0, 1) > price([before], 0, 0, 1)  # bumps: more radians of turning
            near = cv2.distanceTransform(255 - stroke_mask([before], curly.shape).astype(np.uint8) * 255, cv2.DIST_L2, 3)
            assert near[np.clip(np.round(after[:, 1]).astype(int), 0, 255), np.clip(np.round(after[:, 0]).astype(int), 0, 255)].max() <= 4.5
        else:
            assert after is before
    # a row of bumps stays within its height of the line it redraws, bulging away from the centre
    line = np.column_stack([np.linspace(50, 150, 30), np.full(30, 60.0)])
    bumps = scalloped(line, np.array([100.0, 128.0]), 12.0, 3.0)
    assert bumps[:, 1].min() >= 60.0 - 3.0 - 1e-9 and bumps[:, 1].max() <= 60.0 + 1e-9
    assert np.allclose(bumps[0], line[0]) and np.allclose(bumps[-1], line[-1])


def test_brows_are_drawn_as_dark_or_light_as_the_persons(face):
    from robocodraw.face import mesh as fm
    from robocodraw.parts import LIKENESS_PARTS, draw_parts
    from robocodraw.pipeline.sketch import sketch_image

    zones = face_zones(face.mesh, face.person)
    skin = int(np.median(face.image[zones.skin]))
    brows = np.zeros(face.image.shape, np.uint8)
    for brow in (fm.BROW_IMAGE_LEFT, fm.BROW_IMAGE_RIGHT):
        cv2.fillPoly(brows, [np.round(face.mesh.part(brow)).astype(np.int32)], 1)

    def brow_strokes(grey: int):
        image = face.image.copy()
        image[brows.astype(bool)] = grey
        painted = replace(face, image=image)
        parts = draw_parts(None, sketch_image(image)[0], painted, LIKENESS_PARTS)
        return [s for s, p in zip(parts.drawing.strokes, parts.parts) if p == "brow"]

    heavy, light = brow_strokes(int(0.3 * skin)), brow_strokes(int(0.9 * skin))
    closed = [bool(np.allclose(s[0], s[-1], atol=1.0)) for s in heavy]
    assert len(heavy) == 4 and sum(closed) == 2  # two outlines and a line along each middle
    assert len(light) == 2 and not any(np.allclose(s[0], s[-1], atol=1.0) for s in light)  # upper edges only


def test_an_ear_beside_the_face_is_drawn_as_an_ear_joined_to_the_jaw_and_hair_there_is_not(face):
    from robocodraw.face import mesh as fm
    from robocodraw.parts import LIKENESS_PARTS, draw_parts
    from robocodraw.parts.zones import fill_polygons
    from robocodraw.pipeline.sketch import sketch_image

    xy = face.mesh.points[:, :2]
    oval = fill_polygons(face.image.shape, face.mesh.part(fm.FACE_OVAL))
    head = cv2.dilate(oval.astype(np.uint8), np.ones((9, 9), np.uint8))  # a close crop round the face
    for i in fm.EARS:  # an ear standing out on each side, at the height of the eyes and nose
        x, y = xy[i]
        cv2.ellipse(head, (int(x + (8 if x > xy[:, 0].mean() else -8)), int(y)), (9, 16), 0, 0, 360, 1, -1)
    body = np.zeros_like(head)
    body[int(xy[fm.CHIN, 1]) + 10 :, 20:-20] = 1
    body[int(xy[fm.CHIN, 1]) - 10 :, int(xy[fm.CHIN, 0]) - 20 : int(xy[fm.CHIN, 0]) + 20] = 1  # the neck
    person = np.maximum(head, body).astype(np.float32)
    skin = float(np.median(face.image[oval]))
    eared = face.image.copy()
    eared[(head > 0) & ~oval] = int(skin)  # the ears are skin
    haired = face.image.copy()
    haired[(head > 0) & ~oval] = int(0.3 * skin)  # dark hair there instead
    for image, expect_ears in ((eared, True), (haired, False)):
        case = replace(face, image=image, person=person)
        parts = draw_parts(None, sketch_image(image)[0], case, LIKENESS_PARTS)
        jaw = parts.drawing.strokes[parts.parts.index("jaw")]
        joined = [s for s, p in zip(parts.drawing.strokes, parts.parts)  # a C joined to the jaw at both ends
                  if p == "ear" and max(np.min(np.linalg.norm(jaw - end, axis=1)) for end in (s[0], s[-1])) <= 4.0]
        assert len(joined) == (2 if expect_ears else 0), parts.parts
