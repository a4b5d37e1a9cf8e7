import numpy as np
import pypatchworkpp

from pipeline.io.semantickitti import RAW_IDS
from pipeline.lidar.fov import elevation_deg, in_radar_fov, to_radar_frame
from pipeline.lidar.ground import GroundConfig, GroundSegmenter, finite_mask
from pipeline.lidar.testscene import cast, random_scene
from tests.lidar_helpers import T_RADAR_LIDAR


def test_ground_flags_match_patchworkpp_and_find_the_road():
    rng = np.random.default_rng(0)
    pts, truth = cast(random_scene(rng), rng, beams=32, azimuths=1024)
    ours = GroundSegmenter(GroundConfig())(pts, finite_mask(pts))
    # reference: Patchwork++ called directly with the same parameters
    params = pypatchworkpp.Parameters()
    params.enable_RNR = False
    pw = pypatchworkpp.patchworkpp(params)
    pw.estimateGround(np.ascontiguousarray(pts[:, :4]))
    ref = np.zeros(len(pts), bool)
    ref[pw.getGroundIndices()] = True
    assert np.array_equal(ours, ref)
    road = truth == RAW_IDS["road"]
    assert ours[road].mean() > 0.95 and ours[truth == RAW_IDS["building"]].mean() < 0.15


def test_non_finite_points_are_never_ground_and_order_is_kept():
    rng = np.random.default_rng(1)
    pts, _ = cast(random_scene(rng), rng, beams=16, azimuths=512)
    bad = pts.copy()
    bad[::7, 0] = np.nan
    bad[3::11, 3] = np.inf
    fin = finite_mask(bad)
    assert (~fin).sum() > 0
    flags = GroundSegmenter()(bad, fin)
    assert flags.shape == (len(pts),) and not flags[~fin].any()
    # the finite points, segmented on their own, get the same flags in the same order
    assert np.array_equal(flags[fin], GroundSegmenter()(bad[fin], None))
    assert flags[fin].mean() > 0.5


def test_empty_scan_gives_empty_flags():
    flags = GroundSegmenter()(np.zeros((0, 6), np.float32), np.zeros(0, bool))
    assert flags.shape == (0,)


def test_fov_uses_radar_frame_with_z_down():
    # points at 20 m, at heights (lidar frame) giving known elevations from the radar 0.3 m below
    z_lidar = np.array([-0.3, -0.3 + 20 * np.tan(np.radians(1.5)), -0.3 + 20 * np.tan(np.radians(3.0)),
                        -0.3 - 20 * np.tan(np.radians(2.5))])
    pts = np.c_[np.full(4, 20.0), np.zeros(4), z_lidar]
    p_radar = to_radar_frame(pts, T_RADAR_LIDAR)
    assert np.allclose(elevation_deg(p_radar), [0.0, 1.5, 3.0, -2.5])
    assert in_radar_fov(pts, T_RADAR_LIDAR, 2.0, 100.0).tolist() == [True, True, False, False]
    far = np.array([[150.0, 0.0, -0.3], [np.nan, 0.0, 0.0]])
    assert in_radar_fov(far, T_RADAR_LIDAR, 2.0, 100.0).tolist() == [False, False]
