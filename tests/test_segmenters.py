from pathlib import Path

import numpy as np
import pytest
import torch
from scipy.spatial import cKDTree

from pipeline.config import Params
from pipeline.errors import ConfigError, DataFormatError
from pipeline.io.semantickitti import RAW_IDS, write_label
from pipeline.lidar.ground import GroundSegmenter, finite_mask
from pipeline.lidar.metrics import iou_per_class
from pipeline.lidar.segmenters import ScanInput, get_segmenter, registered
from pipeline.lidar.segmenters.simulated import add_errors
from pipeline.lidar.taxonomy import BUILDING, NOISE, VEGETATION, VEHICLE, class_lut, to_classes
from pipeline.lidar.testscene import cast, random_scene

T0 = 1_600_000_000_000_000
SK_LUT = class_lut("semantickitti", Params().label_lidar.class_map.semantickitti)


def scan_of(points, root=Path("."), t_us=T0, ground=None):
    fin = finite_mask(points)
    return ScanInput(points, fin, np.zeros(len(points), bool) if ground is None else ground, t_us, Path(root))


def test_unknown_segmenter_lists_the_registered_ones():
    with pytest.raises(ConfigError) as e:
        get_segmenter("sphereformer")
    for name in ("geometric", "labels", "torchscript", "simulated"):
        assert name in str(e.value)
    assert registered() == ["geometric", "labels", "simulated", "torchscript"]


def test_labels_segmenter_semantickitti_and_nuscenes(tmp_path):
    pts = np.zeros((5, 6), np.float32)
    cfg = Params().label_lidar.labels.model_copy(update={"folder": str(tmp_path / "{sequence}")})
    seq = tmp_path / "seq-1"
    write_label(seq / f"{T0}.label", np.array([10, 70, 50, 252, 0]), np.array([1, 2, 3, 4, 5]))
    ids = get_segmenter("labels", cfg)(scan_of(pts, root=seq))
    assert ids.tolist() == [10, 70, 50, 252, 0]
    # nuScenes general index (official lidarseg .bin): 17 car, 30 vegetation, 28 manmade
    ncfg = cfg.model_copy(update={"format": "nuscenes"})
    np.array([17, 30, 28, 0, 31], np.uint8).tofile(seq / f"{T0}.bin")
    seg = get_segmenter("labels", ncfg)
    lut = class_lut("nuscenes", Params().label_lidar.class_map.nuscenes)
    assert seg.taxonomy == "nuscenes"
    assert to_classes(seg(scan_of(pts, root=seq)), lut).tolist() == [1, 2, 3, 0, 0]
    # challenge index (what lidarseg models output): 4 car, 16 vegetation, 15 manmade, 1 barrier, 7 pedestrian
    np.array([4, 16, 15, 1, 7], np.uint8).tofile(seq / f"{T0}.bin")
    seg16 = get_segmenter("labels", ncfg.model_copy(update={"nuscenes_index": "challenge16"}))
    assert to_classes(seg16(scan_of(pts, root=seq)), lut).tolist() == [1, 2, 3, 3, 0]
    np.array([4, 16, 15, 1, 40], np.uint8).tofile(seq / f"{T0}.bin")
    with pytest.raises(DataFormatError, match="id 40 is not a nuScenes challenge class"):
        seg16(scan_of(pts, root=seq))


def test_labels_segmenter_wrong_length_and_missing_file(tmp_path):
    cfg = Params().label_lidar.labels.model_copy(update={"folder": str(tmp_path)})
    write_label(tmp_path / f"{T0}.label", np.array([10, 70, 50]))
    seg = get_segmenter("labels", cfg)
    with pytest.raises(DataFormatError) as e:
        seg(scan_of(np.zeros((4, 6), np.float32)))
    assert f"{T0}.label" in str(e.value) and "3 labels" in str(e.value) and "4 points" in str(e.value)
    with pytest.raises(DataFormatError, match="does not exist"):
        seg(scan_of(np.zeros((4, 6), np.float32), t_us=T0 + 1))


class HeightModel(torch.nn.Module):
    """Logits from height: 3 channels (road, car, building); intensity decides nothing."""

    def __init__(self):
        super().__init__()
        self.classes = ["road", "car", "building"]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        z = x[:, 2:3]
        return torch.cat([-(z - 0.0).abs(), -(z - 1.0).abs(), -(z - 5.0).abs()], 1)


@pytest.mark.filterwarnings("ignore:`torch.jit.script` is deprecated:DeprecationWarning")
def test_torchscript_segmenter_runs_a_scripted_model(tmp_path):
    path = tmp_path / "m.pt"
    torch.jit.script(HeightModel()).save(str(path))
    cfg = Params().label_lidar.torchscript.model_copy(update={"model": str(path), "chunk_points": 2})
    pts = np.zeros((5, 6), np.float32)
    pts[:, 2] = [0.1, 1.2, 4.0, np.nan, 0.9]
    ids = get_segmenter("torchscript", cfg)(scan_of(pts))
    assert ids.tolist() == [RAW_IDS["road"], RAW_IDS["car"], RAW_IDS["building"], 0, RAW_IDS["car"]]
    bad = cfg.model_copy(update={"classes": ["road", "car"]})
    with pytest.raises(DataFormatError, match="logits of shape"):
        get_segmenter("torchscript", bad)(scan_of(pts))
    with pytest.raises(ConfigError, match="not semantickitti class names"):
        get_segmenter("torchscript", cfg.model_copy(update={"classes": ["road", "car", "house"]}))
    with pytest.raises(DataFormatError, match="does not exist"):
        get_segmenter("torchscript", cfg.model_copy(update={"model": str(tmp_path / "none.pt")}))


def _simulated_scene(tmp_path, seed=5):
    rng = np.random.default_rng(seed)
    pts, truth = cast(random_scene(rng), rng, beams=32, azimuths=1024)
    write_label(tmp_path / "groundtruth" / "lidar" / f"{T0}.label", truth)
    return pts, truth, truth == RAW_IDS["road"]


def test_simulated_segmenter_is_seeded_and_errs_on_every_class(tmp_path):
    pts, truth, ground = _simulated_scene(tmp_path)
    cfg = Params().label_lidar.simulated
    seg = get_segmenter("simulated", cfg)
    ids = seg(scan_of(pts, root=tmp_path, ground=ground))
    assert np.array_equal(ids, seg(scan_of(pts, root=tmp_path, ground=ground)))  # seeded
    other = get_segmenter("simulated", cfg.model_copy(update={"seed": 1}))(scan_of(pts, root=tmp_path, ground=ground))
    assert not np.array_equal(ids, other)
    assert np.array_equal(ids[ground], truth[ground])  # ground points keep their truth
    g, p = to_classes(truth, SK_LUT)[~ground], to_classes(ids, SK_LUT)[~ground]
    pairs = {(a, b) for a, b in zip(g[g != p].tolist(), p[g != p].tolist(), strict=True)}
    for pair in ((VEHICLE, BUILDING), (VEHICLE, NOISE), (BUILDING, VEGETATION), (VEGETATION, BUILDING),
                 (BUILDING, NOISE), (VEGETATION, NOISE)):
        assert pair in pairs, pair
    assert pairs & {(NOISE, VEHICLE), (NOISE, VEGETATION), (NOISE, BUILDING)}
    iou = iou_per_class(p, g)
    assert 0.6 < iou[VEHICLE] < 0.98 and 0.5 < iou[BUILDING] < 0.98 and 0.2 < iou[VEGETATION] < 0.95, iou
    with pytest.raises(DataFormatError, match="does not exist"):
        seg(scan_of(pts, root=tmp_path, t_us=T0 + 5))


def walls(rng, ranges_m, points_per_wall, n_walls=40):
    """Building walls (instance per wall) 6 m long and 3 m high, facing the sensor at each of ``ranges_m``,
    spread in azimuth; ``points_per_wall`` points each. Returns (xyz [N, 3], raw ids [N], instance [N], range [N])."""
    xyz, inst, rng_of = [], [], []
    for k, r in enumerate(ranges_m):
        for w in range(n_walls):
            az = 2 * np.pi * (w + 0.5 * k) / n_walls
            u, z = rng.uniform(-3, 3, points_per_wall), rng.uniform(0, 3, points_per_wall)
            c, s = np.cos(az), np.sin(az)
            xyz.append(np.c_[r * c - u * s, r * s + u * c, z])
            inst += [1 + k * n_walls + w] * points_per_wall
            rng_of += [r] * points_per_wall
    xyz = np.vstack(xyz)
    return xyz, np.full(len(xyz), RAW_IDS["building"]), np.array(inst), np.array(rng_of)


def _error_rate(cfg, xyz, ids, inst, seeds=range(4)):
    wrong = np.zeros(len(ids))
    for s in seeds:
        wrong += add_errors(xyz, ids, np.random.default_rng(s), cfg, instance_ids=inst) != ids
    return wrong / len(seeds)


def test_simulated_errors_grow_with_range_and_sparsity():
    rng = np.random.default_rng(0)
    cfg = Params().label_lidar.simulated.model_copy(update={"building_to_vegetation_rate": 0.1})
    xyz, ids, inst, r = walls(rng, [10.0, 90.0], 400)  # equally dense walls near and far
    wrong = _error_rate(cfg, xyz, ids, inst)
    near, far = wrong[r == 10].mean(), wrong[r == 90].mean()
    assert far > 1.8 * near > 0.02, (near, far)
    flat = _error_rate(cfg.model_copy(update={"range_gain": 0.0}), xyz, ids, inst)
    assert flat[r == 90].mean() < 1.3 * flat[r == 10].mean()  # the range gain makes the difference
    # sparse walls (a point per ~4 m^2 neighbourhood) at the same range err more than dense ones
    xyz_s, ids_s, inst_s, _ = walls(rng, [30.0], 6)
    xyz_d, ids_d, inst_d, _ = walls(rng, [30.0], 400)
    for gain, lo, hi in ((cfg.sparsity_gain, 1.4, np.inf), (0.0, 0.8, 1.2)):  # without the gain: no difference
        c = cfg.model_copy(update={"sparsity_gain": gain})
        sparse = _error_rate(c, xyz_s, ids_s, inst_s, seeds=range(40)).mean()
        dense = _error_rate(c, xyz_d, ids_d, inst_d, seeds=range(20)).mean()
        assert lo < sparse / dense < hi, (gain, sparse, dense)


def test_simulated_errors_are_spatially_coherent(tmp_path):
    pts, truth, ground = _simulated_scene(tmp_path, seed=3)
    ids = get_segmenter("simulated", Params().label_lidar.simulated)(scan_of(pts, root=tmp_path, ground=ground))
    m = ~ground & finite_mask(pts)
    xyz, wrong = pts[m, :3].astype(float), (ids != truth)[m]
    rate = wrong.mean()
    assert 0.03 < rate < 0.4, rate
    _, nb = cKDTree(xyz).query(xyz[wrong], k=2)
    both = wrong[nb[:, 1]].mean()  # share of wrong points whose nearest neighbour is wrong too
    assert both > 0.6 and both > 3 * rate, (both, rate)  # salt-and-pepper would give about ``rate``


def test_simulated_segmenter_mislabels_vehicles_whole_and_in_parts():
    rng = np.random.default_rng(2)
    cfg = Params().label_lidar.simulated.model_copy(update={"vehicle_whole_rate": 0.2, "vehicle_part_rate": 0.3})
    xyz, inst = [], []
    for v in range(60):  # 60 boxes of car points at 8-60 m
        az, r = 2 * np.pi * v / 60, 8 + v
        box = rng.uniform([-2, -0.9, 0.2], [2, 0.9, 1.6], (150, 3))
        xyz.append(box + [r * np.cos(az), r * np.sin(az), 0])
        inst += [v + 1] * 150
    xyz, inst = np.vstack(xyz), np.array(inst)
    ids = np.full(len(xyz), RAW_IDS["car"])
    out = to_classes(add_errors(xyz, ids, np.random.default_rng(0), cfg, instance_ids=inst), SK_LUT)
    share_wrong = np.bincount(inst, out != VEHICLE)[1:] / 150
    whole = share_wrong > 0.95
    part = (share_wrong > 0.1) & (share_wrong < 0.7)
    assert 3 <= whole.sum() <= 40 and part.sum() >= 3, share_wrong.round(2)
    for v in np.flatnonzero(part) + 1:  # a part is the top (as building) or the bottom (as noise) of the car
        sel = (inst == v) & (out != VEHICLE)
        z_wrong, z_ok = xyz[sel, 2], xyz[(inst == v) & (out == VEHICLE), 2]
        top = np.median(z_wrong) > np.median(z_ok)
        if (out[sel] == BUILDING).mean() > 0.9:
            assert top
        elif (out[sel] == NOISE).mean() > 0.9:
            assert not top
    assert set(out[whole.repeat(150)].tolist()) <= {BUILDING, NOISE}


def test_simulated_segmenter_confuses_fences_and_hedges_with_vegetation():
    rng = np.random.default_rng(4)
    cfg = Params().label_lidar.simulated.model_copy(update={"fence_to_vegetation_rate": 0.3,
                                                            "hedge_to_fence_rate": 0.3})
    xyz, ids, inst = [], [], []
    for k in range(90):  # 30 fences (planes 1.5 m high), 30 hedges (1.2 m), 30 tree crowns (2-6 m), 10-40 m away
        kind, az, r = k % 3, 2 * np.pi * k / 90, 10 + k / 3
        box = (([-3, -0.02, 0], [3, 0.02, 1.5]), ([-3, -0.5, 0], [3, 0.5, 1.2]), ([-2, -2, 2], [2, 2, 6]))[kind]
        pts = rng.uniform(*box, (200, 3))
        xyz.append(pts + [r * np.cos(az), r * np.sin(az), 0])
        ids += [RAW_IDS["fence"] if kind == 0 else RAW_IDS["vegetation"]] * 200
        inst += [k + 1] * 200
    xyz, ids, inst = np.vstack(xyz), np.array(ids), np.array(inst)
    out = add_errors(xyz, ids, np.random.default_rng(0), cfg, instance_ids=inst)
    kind = (inst - 1) % 3
    whole = {name: np.bincount(inst[kind == k], out[kind == k] == raw)[1 + k::3] / 200
             for k, name, raw in ((0, "fence", RAW_IDS["vegetation"]), (1, "hedge", RAW_IDS["fence"]),
                                  (2, "tree", RAW_IDS["fence"]))}
    assert 2 <= (whole["fence"] > 0.95).sum() <= 25, whole["fence"]  # whole fences as vegetation
    assert 2 <= (whole["hedge"] > 0.95).sum() <= 25, whole["hedge"]  # whole hedges as fence
    assert (whole["tree"] > 0.5).sum() == 0  # tall vegetation is no hedge


def test_refinement_never_loses_vehicles_of_the_simulated_segmenter(tmp_path):
    from pipeline.lidar.refine import RefineConfig, refine

    for seed in (5, 6):
        pts, truth, ground = _simulated_scene(tmp_path, seed)
        ids = get_segmenter("simulated", Params().label_lidar.simulated)(scan_of(pts, root=tmp_path, ground=ground))
        g, raw = to_classes(truth, SK_LUT), to_classes(ids, SK_LUT)
        m = ~ground & finite_mask(pts)
        assert ((g == VEHICLE) & (raw != VEHICLE))[m].sum() > 0  # the segmenter does miss vehicle points
        out, _ = refine(pts[:, :3], raw, RefineConfig(radius_m=3.0, eps_m=3.5, min_cluster_points=5,
                                                       planar_ratio=0.2), mask=m)
        assert ((out == VEHICLE) & (g == VEHICLE)).sum() >= ((raw == VEHICLE) & (g == VEHICLE)).sum()
        before, after = iou_per_class(raw[m], g[m]), iou_per_class(out[m], g[m])
        assert after[VEHICLE] >= before[VEHICLE]
        assert after[BUILDING] > before[BUILDING] and after[VEGETATION] > before[VEGETATION], (before, after)


def test_geometric_segmenter_on_a_ray_cast_street():
    rng = np.random.default_rng(0)
    pts, truth = cast(random_scene(rng), rng)  # 64 beams x 2048 azimuths
    fin = finite_mask(pts)
    ground = GroundSegmenter()(pts, fin)
    ids = get_segmenter("geometric", Params().label_lidar.geometric)(ScanInput(pts, fin, ground, T0, Path(".")))
    m = ~ground
    iou = iou_per_class(to_classes(ids[m], SK_LUT), to_classes(truth[m], SK_LUT))
    assert iou[1] > 0.8 and iou[3] > 0.6 and iou[2] > 0.25, iou
    assert np.all(ids[ground] == 0)
