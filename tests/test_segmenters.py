from pathlib import Path

import numpy as np
import pytest
import torch

from pipeline.config import Params
from pipeline.errors import ConfigError, DataFormatError
from pipeline.io.semantickitti import RAW_IDS, write_label
from pipeline.lidar.ground import GroundSegmenter, finite_mask
from pipeline.lidar.metrics import iou_per_class
from pipeline.lidar.segmenters import ScanInput, get_segmenter, registered
from pipeline.lidar.taxonomy import BUILDING, VEGETATION, class_lut, to_classes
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


def test_simulated_segmenter_adds_seeded_errors_of_the_two_kinds(tmp_path):
    rng = np.random.default_rng(5)
    pts, truth = cast(random_scene(rng), rng, beams=32, azimuths=1024)
    write_label(tmp_path / "groundtruth" / "lidar" / f"{T0}.label", truth)
    cfg = Params().label_lidar.simulated
    seg = get_segmenter("simulated", cfg)
    ground = truth == RAW_IDS["road"]
    ids = seg(scan_of(pts, root=tmp_path, ground=ground))
    assert np.array_equal(ids, seg(scan_of(pts, root=tmp_path, ground=ground)))  # seeded
    other = get_segmenter("simulated", cfg.model_copy(update={"seed": 1}))(scan_of(pts, root=tmp_path, ground=ground))
    assert not np.array_equal(ids, other)
    g, p = to_classes(truth, SK_LUT), to_classes(ids, SK_LUT)
    changed = g != p
    assert set(zip(g[changed].tolist(), p[changed].tolist(), strict=True)) <= {(BUILDING, VEGETATION),
                                                                               (VEGETATION, BUILDING)}
    b2v = ((g == BUILDING) & (p == VEGETATION)).sum() / (g == BUILDING).sum()
    v2b = ((g == VEGETATION) & (p == BUILDING)).sum() / (g == VEGETATION).sum()
    assert 0.19 <= b2v < 0.35 and 0.07 < v2b < 0.13
    with pytest.raises(DataFormatError, match="does not exist"):
        seg(scan_of(pts, root=tmp_path, t_us=T0 + 5))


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
