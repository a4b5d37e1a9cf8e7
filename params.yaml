# radseg parameters: one section per stage, validated by pipeline/config/ (unknown keys are errors).
# Change a value here (or `dvc exp run -S section.key=value`) and `dvc repro` reruns what depends on it.

data:
  raw_dir: data/raw          # one Boreas-layout folder per sequence
  work_dir: data/work        # per-sequence zarr stores written by the stages
  dataset: boreas            # boreas | oxford
  sequences:                 # every sequence the pipeline runs on (simulated ones are defined in simulate.sequences)
    - boreas-2024-06-02-13-40
    - boreas-2024-06-03-10-15
    - boreas-2024-06-04-14-30
    - boreas-2024-06-05-09-05
    - boreas-2024-06-06-16-45
    - boreas-2024-06-07-11-20
    - boreas-2024-06-08-15-30
  train: [boreas-2024-06-02-13-40, boreas-2024-06-03-10-15, boreas-2024-06-04-14-30, boreas-2024-06-05-09-05]  # training
                             # split: rain, clear, clear, fog. The rain drive was added when the network, trained
                             # without rain, over-predicted vegetation in it: val IoU vehicle/vegetation/building
                             # 0.234/0.095/0.442 -> 0.353/0.279/0.504 (python bench/eval_model.py)
  val: [boreas-2024-06-08-15-30]   # validation split: neither trained on nor reported (thresholds are chosen here)
  test: [boreas-2024-06-06-16-45, boreas-2024-06-07-11-20]    # test split (the last one in rain)

compute:                     # not a DVC param of any stage: results are identical for any value (a test checks)
  workers: 0                 # processes for the per-scan loops of label_lidar, refine_labels, evaluate_labels,
                             # segment_radar, evaluate_segmentation and localize_osm (0: every core); segment_ground
                             # runs its scans in order in one process (Patchwork++ carries state from scan to scan)
  device: auto               # where train and segment_radar run the network: auto (CUDA when torch sees a GPU, training
                             # in bfloat16 mixed precision there; else the CPU) | cpu | cuda. Hardware, not a result
                             # setting: a GPU rounds differently, so its model and masks differ slightly from the CPU's

simulate:
  world_seed: 7              # seed of the city (streets, buildings, trees, furniture); one city for all drives
  world_size_m: 600.0        # side of the square city (m)
  profile: default           # default | tiny (tiny replaces sensors and city size, for tests)
  workers: 2                 # processes simulating sequences in parallel
  start_still_s: 3.0         # every drive starts at rest this long (s) before pulling away, like Boreas (gyro bias);
                             # all sensors record it; route_length_m counts driven metres only
  sequences:                 # one drive each: Boreas-style name (sets the timestamps), seed, length, weather
                             # (rain_rate_mm_h / snow_rate_mm_h: rain 5 mm/h, "moderate" in the AMS glossary's 2.5-7.6,
                             # and snow 1 mm/h melted by default, pipeline/sim/weather.py DEFAULT_RATES_MM_H)
    - {name: boreas-2024-06-02-13-40, seed: 17, route_length_m: 380.0, weather: rain, traffic_density: 1.0, vegetation_density: 1.0}
    - {name: boreas-2024-06-03-10-15, seed: 11, route_length_m: 380.0, weather: clear, traffic_density: 1.0, vegetation_density: 1.0}
    - {name: boreas-2024-06-04-14-30, seed: 12, route_length_m: 380.0, weather: clear, traffic_density: 1.5, vegetation_density: 1.0}
    - {name: boreas-2024-06-05-09-05, seed: 13, route_length_m: 380.0, weather: fog, traffic_density: 0.7, vegetation_density: 1.2}
    # the two test drives: >= 1.2 km (all eight KITTI lengths 100-800 m get many segments), at least 2 left and
    # 2 right turns, and one street driven twice the same way (a loop that closes, like Boreas' Glen Shields);
    # a seeded search over random walks of the city finds such a route (pipeline/sim/trajectory.py: plan_route)
    - {name: boreas-2024-06-06-16-45, seed: 14, route_length_m: 1250.0, weather: clear, traffic_density: 1.0, vegetation_density: 0.8,
       min_left_turns: 2, min_right_turns: 2, repeat_street: true}
    - {name: boreas-2024-06-07-11-20, seed: 15, route_length_m: 1250.0, weather: rain, traffic_density: 1.2, vegetation_density: 1.0,
       min_left_turns: 2, min_right_turns: 2, repeat_street: true}
    # the validation drive (data.val): >= 800 m in rain, so every KITTI length counts on it too
    - {name: boreas-2024-06-08-15-30, seed: 16, route_length_m: 820.0, weather: rain, traffic_density: 1.0, vegetation_density: 1.0,
       min_left_turns: 1, min_right_turns: 1}
  lidar:
    beams: 32                # lasers; elevations span elevation_min_deg..elevation_max_deg, denser near horizontal
    azimuth_steps: 192       # firings per 0.1 s revolution (1.9 deg): with 32 beams, 380 m training drives and
                             # libdeflate radar PNGs the default dataset stays under 3 GB (3.28 GB at 256 steps, 410 m
                             # training drives and zlib RLE PNGs; the data grows with drive time, ~4.9 MB per second)
    elevation_min_deg: -25.0 # lowest beam (Boreas' Alpha Prime: about -25)
    elevation_max_deg: 15.0  # highest beam (about +15)
    max_range_m: 120.0       # farthest return (m)
    range_noise_m: 0.02      # std of range noise (m), grows with range
    dropout: 0.02            # chance a return is lost (more on dark, far, grazing surfaces)
  radar:
    azimuths: 400            # rows per 0.25 s sweep (Navtech CIR304-H)
    range_bins: 3360         # bins of 0.04381 m (147 m)
    horizontal_beam_deg: 1.8 # -3 dB horizontal beam width
    vertical_fov_deg: 1.8    # half-angle of the vertical beam
    rays_horizontal: 5       # rays across the horizontal beam per azimuth
    rays_vertical: 3         # elevations inside the vertical beam
    compress_level: 1        # libdeflate level of the radar PNGs (1-12; rows unfiltered so readers only inflate):
                             # level 1 is 5 % smaller than zlib RLE 6 and twice as fast (816 vs 863 kB/scan, 13 vs
                             # 26 ms); 12 saves 3 % more at 17x the time (the 3 GB budget and the 8-min generation)
    # the Navtech effects (docs/simulation.md, "Radar: Navtech effects")
    doppler_beta_s: 0.049    # Doppler range shift (s): a return moves by -beta * v_r (v_r the radar's velocity along the
                             # ray); 0.049 s and the sign as utiasASRL steam_icp's Boreas Navtech correction
    noise_looks: 1.0         # looks of the receiver noise per bin before the range window (1: one chirp's FFT power,
                             # exponential); the window (range main lobe) makes it ~3-look and correlated over the cell
    noise_near_rise: 5.0     # noise floor mean near the sensor = (1 + this) x far floor, falling off over 6 m; keeps the
                             # floor's 99.9th percentile where the former 24-look floor (rise 12) had it (tiny world)
    speckle_looks: 1.0       # looks of the speckle multiplying every return before the blur (1: fully developed speckle)
    facade_reflection_loss_db: 6.0  # loss of one specular bounce on a building facade (concrete/brick reflect
                             # 20-50 % of the power at 77 GHz: 3-7 dB); a ghost path takes two bounces
    multipath_max_leg_m: 40.0  # longest facade -> target leg of a ghost path (m); 0 switches the ghosts off
    point_target_width_m: {pole: 0.3, sign: 0.6, trunk: 0.5, vehicle: 2.0}  # small targets: power falls as r^-4
                             # beyond width / beam width (9.5 m for a pole, 64 m for a car), r^-2 before; widths of the
                             # simulated objects
    rotation_rate_std: 0.001 # relative std of the rotation rate per sweep (4 Hz nominal; an estimate: Boreas' radar
                             # frame periods vary by a fraction of a millisecond around 250 ms)
    azimuth_time_jitter_us: 5.0  # std of the reported azimuth time's error (µs; an estimate of the timestamping jitter)
    encoder_jitter_counts: 0.5   # std of the reported encoder count's error (of 5600 per turn; an estimate)
    calib_error_m: 0.03      # horizontal error of the written calib/T_radar_lidar.txt (m; "a few cm", issue 10); the
                             # true one is groundtruth/calib/T_radar_lidar.txt
    calib_error_deg: 0.2     # yaw error of the written calibration (deg; issue 10: 0.1-0.3)
  imu:
    rate_hz: 200.0           # samples per second (>= 100)
    grade: tactical          # tactical | mems: sets every error figure below that is not given (pipeline/config/sim.py
                             # IMU_GRADES). tactical: Boreas' imu.csv comes from an Applanix POS LV, a tactical-grade
                             # (FOG-class) IMU: turn-on gyro bias 3 deg/h, bias instability 1 deg/h (Gauss-Markov,
                             # 300 s), rate random walk 3e-8 rad/s/sqrt(s), scale 300 ppm, misalignment 0.2 mrad; accel
                             # bias 3e-3 m/s^2 (~300 ug), instability 5e-4 m/s^2 (~50 ug), scale 300 ppm -- typical
                             # data-sheet figures of that class (LN-200-like), not Applanix's own sheet; white noise as
                             # the earlier model (0.001 rad/s, 0.02 m/s^2 per sample). mems: the earlier model
                             # (bias 0.002 rad/s, scale 0.5 %, no bias drift, no misalignment), reproduced exactly.
                             # Set any figure (gyro_bias_rps, gyro_bias_instability_rps, gyro_bias_corr_s,
                             # gyro_rate_random_walk, gyro_noise_rps, gyro_scale_error, misalignment_rad,
                             # accel_bias_mps2, accel_bias_instability_mps2, accel_bias_corr_s, accel_noise_mps2,
                             # accel_scale_error) here to override the grade's.
  weather:                   # the radar's weather model (pipeline/sim/weather.py; docs/simulation.md ## Weather)
    frequency_ghz: 77.0      # carrier for the ITU-R P.838-3 rain coefficients (Navtech CIR: 76-77 GHz)
    polarisation: H          # P.838-3 coefficient set (H or V; at 77 GHz they differ by < 1.5 %)
    snow_attenuation_factor: 0.5  # snow attenuates like rain of its melted rate times this (an assumption: dry ice
                             # absorbs far less than water; not from a measurement)
    fog_attenuation_db_per_m: 0.0005  # two-way loss in fog (dB/m), the earlier model's value
    clutter_db: -72.0        # rain/snow volume clutter per bin at 10 m for Ze = 200 mm^6/m^3 (1 mm/h of rain), dB on
                             # the simulator's scale (0 dB: a beam-filling sigma0 = 0 dB surface at 10 m; noise floor
                             # -70); scales with Ze (Marshall-Palmer Z = 200 R^1.6; snow Gunn-Marshall Z = 2000 S^2 x
                             # |K|^2 ice/water) and r^-2. Estimate: Rayleigh eta = pi^5 |K|^2 Z / lambda^4 (|K|^2 0.7,
                             # lambda 3.9 mm) over the bin volume of a 1.8 x 3.6 deg beam and 4.4 cm bins gives -51 dB;
                             # Mie scattering at 77 GHz lowers it by a few dB (-54..-61). Set below that range: at -60
                             # the clutter fills the 12 strongest bins of most azimuths of the sparse tiny world and
                             # CFEAR-3 stops moving there (tests/test_odometry_tiny_world.py), which no Navtech rain
                             # drive shows. With the Navtech effects' 1-look noise and speckle the cliff moved: on the
                             # tiny rain drive (5 mm/h) CFEAR-3 registers nothing at -65 (every scan degraded) and
                             # locks onto the static near-range halo at -68 (100 % end error); -70 and -72 drive
                             # normally (2.3 / 2.4 % end error, clear 2.5 %); -72 leaves 4 dB to the cliff
                             # (python bench/tune_rain_clutter.py -65 -68 -70 -72 -80) -- chosen on the
                             # tiny world, never the test drives
    clutter_max_range_m: 200.0 # no volume clutter beyond (m): past the radar's range, i.e. everywhere in the scan
    radome_loss_db: 1.0      # mean two-way loss of the radome's water film at 1 mm/h (dB), growing as rate^0.5: 2.2 dB
                             # at 5 mm/h, "a loss of a few dB" (issue 10); chosen, not measured
    radome_rate_exponent: 0.5  # film loss ~ rate^this (a thicker film at higher rates, saturating); chosen
    radome_variation: 0.5    # rms relative variation of the film loss over azimuth (rivulets, drops); chosen
    radome_period_s: 20.0    # typical period of the film pattern's drift (s); chosen ("changing slowly")
    snow_radome_factor: 0.5  # melting snow wets the radome like rain of this x its melted rate; chosen
    spray_db: -40.0          # tyre-spray clutter per bin at 10 m around a vehicle at 10 m/s on a 5 mm/h wet road (dB,
                             # simulator scale; ~ speed^2, capped at 2x): ~14 dB over the 5 mm/h rain clutter there, as
                             # a spray cloud holds more water per m^3 than the rain; chosen, not measured
    spray_range_m: 50.0      # spray of moving vehicles nearer than this (m)
    spray_radius_m: 2.0      # radius of a vehicle's spray cloud (m): about a car's half length
    wet_ground_db: -5.0      # dB added to road/sidewalk/grass backscatter in rain (a water film reflects the grazing
                             # beam forward); chosen, within the few-dB drop wet asphalt shows at mm-wave
  osm:                       # the flaws of the synthetic map.osm (pipeline/sim/osm.py; docs/simulation.md "The OSM map").
                             # Published OSM building accuracy: mean deviation under 3 m from the 1:5000 cadastre in
                             # Lombardy (Brovelli & Zamboni 2018), about 4 m in Munich (Fan et al. 2014). These values
                             # give a mean displacement of 2.92 m per building (median 2.24, p90 6.14; 1.52 m without
                             # the roof traces), the better-mapped end of that range
    offset_m: 1.5            # one shift of the whole map (m): the imagery's misregistration
    building_sigma_m: 0.3    # per-building tracing jitter (m, std per axis): about a pixel of 0.3 m imagery
    simplify_m: 1.2          # outlines simplified with this tolerance (m): OSM's ~1 m precision
    missing: 0.04            # share of the buildings not mapped
    invented: 0.03           # buildings drawn where none stands (sheds since demolished), per real building
    off_nadir_deg: 10.0      # off-nadir angle of the imagery traced (satellite imagery: mostly 5-25 deg)
    roof_traced: 0.5         # share of the outlines traced at the roof and not moved to the base (OSM asks mappers to
                             # move them; not all do): shifted by height x tan(off_nadir_deg), 1.1-7 m for the city's
                             # 4-40 m buildings, all in one direction, away from the satellite. Set by the published
                             # accuracy above, not by a localization result; docs/localization.md gives data.val's
                             # localization under this and five other map models (the earlier default: roof_traced 0)

segment_ground:
  patchwork:                 # Patchwork++ (pypatchworkpp.Parameters), lidar frame, metres
    sensor_height: 1.9       # lidar height above the ground (synthetic world: 1.9; Patchwork++ default 1.723)
    max_range: 80.0          # farther points are not ground candidates
    min_range: 2.7           # nearer points are not ground candidates
    th_dist: 0.125           # point-to-plane distance threshold of a ground patch
    uprightness_thr: 0.707   # min |normal z| of a ground patch
    num_iter: 3              # plane-fit iterations per patch
    enable_RNR: false        # reflected-noise removal; needs KITTI-like 0..1 intensities
    enable_RVPF: true        # region-wise vertical plane fitting
    enable_TGR: true         # temporal ground revert
  fov:                       # the radar's field of view, seen from the radar origin
    enabled: true            # false: no vertical-FOV cut (the paper's ablation; the range cut stays)
    half_vfov_deg: 1.8       # vertical FOV, degrees either side of the radar's horizontal plane (= simulate.radar.vertical_fov_deg)
    max_range_m: null        # radar range (m): farther points (horizontally) are outside; null = bins x resolution of the radar

label_lidar:
  segmenter: simulated       # geometric | labels | torchscript | simulated (synthetic world only)
  geometric:                 # shape features, no weights; thresholds chosen on data.val (every 6th scan, 164) by
                             # `python bench/tune_geometric.py --every 6`, one coordinate round: mean IoU of vehicle,
                             # vegetation, building 0.259 -> 0.421 (0.355/0.041/0.379 -> 0.419/0.173/0.670)
    voxel_m: 0.25            # feature voxel size
    feature_radius_m: 2.0    # neighbourhood radius of the shape features (val: 0.75 0.304, 1.5 0.419, 2.0 0.421, 2.25 0.414)
    cluster_voxel_m: 1.0     # voxel centroids closer than this join one cluster
    ref_range_m: 10.0        # beyond this range the cluster radius grows in proportion to range
    feature_ref_range_m: 20.0  # beyond this range the feature radius grows in proportion to range
    min_cluster_points: 1    # smaller clusters are noise (other-object) (val: 15 0.259, 5 0.288, 1 0.297; 1 is the bound)
    vehicle_length_m: [2.5, 13.0]  # vehicle footprint long side range
    vehicle_width_m: [0.0, 3.2]    # footprint short side range (0: a car seen from one side is a line)
    vehicle_height_m: [1.0, 4.2]   # vehicle top above ground range
    planar_thr: 0.5          # planarity (s2-s3)/s1 above this is a surface
    scatter_thr: 0.35        # scatter s3/s1 above this is vegetation (val: flat, 0.258-0.259 over 0.15-0.4)
    building_min_height_m: 2.0  # vertical surfaces under a column taller than this are buildings, else fences
    pole_max_width_m: 0.2    # tall clusters with a narrower footprint are poles (val: flat, 0.296-0.298)
    low_height_m: 0.1        # points lower than this above the ground are other-object (val: 0.25 0.298, 0.1 0.303)
    sparse_max_neighbours: 12  # high voxels with at most this many neighbour voxels and no surface are vegetation
  labels:                    # per-scan label files from a model run elsewhere
    folder: data/raw/{sequence}/predictions  # {sequence} becomes the sequence folder name
    format: semantickitti    # semantickitti (<t_us>.label, uint32) | nuscenes (<t_us>.bin, uint8)
    nuscenes_index: general32  # ids in nuscenes files: general32 (official lidarseg) | challenge16
  torchscript:               # scripted model: points [N, 4] x, y, z, intensity in; logits [N, C] out
    model: data/models/lidar_seg.pt  # torch.jit file
    classes: []              # taxonomy name per logit channel (empty: the model's `classes` attribute)
    taxonomy: semantickitti  # semantickitti | nuscenes
    chunk_points: 200000     # points per forward pass
  simulated:                 # ground truth + model-like errors (stands in for a pretrained network; see
                             # pipeline/lidar/segmenters/simulated.py). Each *_rate is that of a near, dense point,
                             # patch or segment, multiplied by the difficulty (1 + range_gain r / range_ref_m)
                             # (1 + sparsity_gain max(0, 1 - n / dense_neighbours)), capped at max_rate.
                             # Rates chosen on data.val with `python bench/sim_segmenter_quality.py --every 10`
                             # (98 scans, 57.6k in-FOV points), point IoU vehicle / vegetation / building raw ->
                             # refined: building_to_vegetation 0.08, vegetation_to_building 0.04, fine 0.03, vehicle
                             # part 0.08, whole 0.03: 0.874 / 0.256 / 0.689 -> 0.874 / 0.355 / 0.789; b2v 0.04, v2b
                             # 0.03, fine 0.02, part 0.1, whole 0.04: 0.845 / 0.371 / 0.778 -> 0.845 / 0.453 / 0.826;
                             # b2v 0.05, v2b 0.02, fine 0.03, part 0.12: 0.830 / 0.338 / 0.752 -> 0.830 / 0.427 / 0.812;
                             # chosen (below): 0.844 / 0.418 / 0.801 -> 0.844 / 0.498 / 0.841 (raw error rate of object
                             # points, all of the scan: 0.09 at 0-10 m, 0.16 at 20-40 m, 0.22 at 40-80 m, 0.33 beyond);
                             # seeds 1 / 2: 0.863 / 0.402 / 0.800 and 0.852 / 0.397 / 0.792 raw; all 979 val scans
                             # (--every 1): 0.846 / 0.404 / 0.798 -> 0.846 / 0.469 / 0.834
    groundtruth_dir: groundtruth/lidar  # per-scan .label files, relative to the sequence folder
    range_ref_m: 50.0        # range r (horizontal, m) at which the range factor is 1 + range_gain
    range_gain: 1.0          # far points are harder: fewer beams hit them, less context
    sparsity_gain: 1.0       # isolated points are harder: a network sees little shape around them
    density_radius_m: 1.5    # n: non-ground neighbours counted within this radius
    dense_neighbours: 20     # a point with this many neighbours is not sparse
    max_rate: 0.9            # cap of every rate after the difficulty factor
    point_noise_rate: 0.003  # isolated points flipped to a random other class (the few salt-and-pepper errors)
    fine_patch_m: 0.75       # size of the fine patches (Voronoi cells of one random seed per voxel of this size)
    boundary_m: 0.5          # a bleeding fine patch takes the class of another object within this distance
    boundary_rate: 0.05      # fine patches bleeding across an object boundary (blurred borders: car/hedge, wall/tree)
    vegetation_fine_to_building_rate: 0.02  # fine vegetation patches as building (building clusters inside trees)
    patch_m: 3.0             # size of the patches of the three errors below
    building_to_vegetation_rate: 0.03  # building patches as vegetation (facades behind trees, irregular walls)
    vegetation_to_building_rate: 0.02  # vegetation patches as building (dense, flat-looking crowns beside walls)
    object_to_noise_rate: 0.02  # building / vegetation patches as noise (low or sparse parts read as clutter)
    segment_link_m: 1.0      # points without an instance id form segments through touching voxels of this size
    vehicle_whole_rate: 0.04  # whole vehicles as building or noise (small, far, few-point vehicles)
    vehicle_to_building_share: 0.5  # share of those labelled building (the rest noise)
    vehicle_part_rate: 0.1   # vehicles with their top as building (van / bus roofs) or their bottom as noise (wheels)
    vehicle_part_fraction: 0.3  # mean share of the vehicle's height that part takes
    fence_to_vegetation_rate: 0.15  # whole fences / low structures as vegetation
    hedge_to_fence_rate: 0.1  # low vegetation segments (hedges) as fence
    hedge_max_height_m: 2.0  # vegetation segments of smaller vertical extent count as hedges
    noise_object_rate: 0.2   # poles, signs, persons labelled as the nearest object (a pole at a wall as building)
    seed: 0                  # random seed (combined with each scan's time)
  class_map:                 # source class -> noise | vehicle | vegetation | building (SPEC section 1)
    semantickitti:           # SemanticKITTI training classes (raw ids collapse via the learning map)
      unlabeled: noise
      car: vehicle
      bicycle: vehicle
      motorcycle: vehicle
      truck: vehicle
      other-vehicle: vehicle
      person: noise
      bicyclist: noise
      motorcyclist: noise
      road: noise
      parking: noise
      sidewalk: noise
      other-ground: noise
      building: building
      fence: building
      vegetation: vegetation
      trunk: vegetation
      terrain: noise
      pole: noise
      traffic-sign: noise
    nuscenes:                # nuScenes-lidarseg challenge classes
      ignore: noise
      barrier: building
      bicycle: vehicle
      bus: vehicle
      car: vehicle
      construction_vehicle: vehicle
      motorcycle: vehicle
      pedestrian: noise
      traffic_cone: noise
      trailer: vehicle
      truck: vehicle
      driveable_surface: noise
      other_flat: noise
      sidewalk: noise
      terrain: noise
      manmade: building
      vegetation: vegetation

refine_labels:               # Algorithm 1; thresholds chosen on data.val by `python bench/tune_refine.py --rounds 1 --every 6`
                             # (coordinate search over the labels of the simulated segmenter of this commit; score:
                             # vegetation + building IoU of the refined labels, a setting lowering vehicle IoU excluded):
                             # 1.314 with the earlier thresholds -> 1.360; refined veh/veg/bld 0.847 / 0.511 / 0.849
  enabled: true              # false: raw labels pass through (the paper's "without refinement" ablation)
  eps_m: 3.5                 # DBSCAN eps over vegetation points (val: 1.5 1.350, 2.5 1.354, 3.5 1.357, 4.5 1.353)
  min_samples: 5             # DBSCAN min_samples
  min_cluster_points: 5      # vegetation clusters with fewer points get no box (val: 1 and 5 tie at 1.357, 30 1.354)
  aabb_margin_m: 0.2         # shrink each box by this much on every side (val: 0 1.357, 0.2 1.360, 0.5 1.358)
  aabb_relabel: [noise, building]  # classes a vegetation box turns into vegetation (vehicles are kept)
  radius_m: 3.5              # r: neighbourhood radius of the line/plane test (val: 1.6 1.134, 3.0 1.314, 3.5 1.327,
                             # 4.0 1.297)
  min_neighbours: 4          # n: the test runs when a neighbourhood has more points than this (val: 2 1.341, 4 1.357,
                             # 10 1.327)
  linear_ratio: 0.1          # linear if s2/s1 is below this (val: 0.05 1.3567, 0.1 1.3573, 0.2 1.336)
  planar_ratio: 0.2          # planar if s3/s2 is below this (val: 0.1 1.346, 0.2 1.357, 0.3 1.299)
  scope: nonground           # points that take part: fov (non-ground inside the radar FOV) | nonground (val: 1.209 vs 1.314)

evaluate_labels:
  groundtruth_dir: groundtruth/lidar  # per-scan truth relative to the sequence (sequences without it are skipped)
  metrics: data/metrics/labels.json   # flat IoU metrics, raw vs refined, per sequence and overall
  reports_dir: data/reports/labels    # one before/after BEV PNG per sequence
  bev_half_width_m: 50.0     # the picture covers +-this around the lidar
  bev_px_per_m: 8.0          # picture resolution
  compare_segmenters: [geometric]  # also score these segmenters (raw and refined) on the same points
  compare_every: 4           # ... on every 4th scan only (they rerun segmenter + refinement; the configured labels: every scan)

render_bev:
  range_pool: 4              # raw range bins pooled (max) into one BEV bin
  min_range_m: 2.5           # no supervision nearer than this (m)
  max_range_m: 80.0          # LiDAR supervision range (m): bins beyond are unsupervised
  max_gap_ms: 100.0          # an azimuth is supervised only with a LiDAR scan within this time (ms)
  time_quantum_us: 1000      # point/azimuth times rounded to this before pose interpolation (us)
  label_azimuth_halfwidth_deg: 0.9  # each LiDAR point labels the azimuth rows within this angle (radar beam half-width)
  label_range_halfwidth_m:   # ... and the range bins within this distance (m; radar range spread), per class (or one
                             # value for all; 0/0 = one bin). A wall is a thin reflector, foliage a volume: on data.val
                             # (`python bench/bev_label_quality.py --doppler 0 0.049 --range-halfwidth 0.5 0.5/0.5/0.25
                             # 0.5/0.75/0.25 0.75/0.5/0.25 0.5/0.5/0 --every 4`, labels vs radar truth, IoU vehicle/
                             # vegetation/building, with the Doppler shift): 0.5 everywhere 0.225/0.264/0.381; building
                             # 0.25 0.225/0.264/0.440; building 0 0.225/0.264/0.374; vegetation 0.75 +0.005, vehicle
                             # 0.75 +0.008 (within noise: kept at 0.5)
    vehicle: 0.5
    vegetation: 0.5
    building: 0.25
  label_range_behind_m:      # ... and this much farther in range only (m; one value or per class): the radar sees
                             # into a canopy whose face is all the LiDAR sees (its returns fade over metres behind).
                             # Labels vs the radar truth on data.val (`python bench/bev_label_quality.py --accumulate
                             # 500 --vote-window 8000 --vote-cell 2 --range-behind 0 0/0.25/0 0/0.5/0 0/1/0`),
                             # vegetation IoU / precision / recall: 0 0.310/0.51/0.45, 0.25 0.322, 0.5 0.334/0.47/0.54,
                             # 1.0 0.330/0.42/0.60. The network trained on them (vote_window_ms 0), vs the radar truth
                             # on data.val (`python bench/eval_model.py --truth`), vehicle / vegetation / building IoU:
                             # 0 m 0.267/0.372/0.436, 0.5 m 0.267/0.387/0.450
    vehicle: 0.0
    vegetation: 0.5
    building: 0.0
  doppler_beta_s: 0.049      # labels drawn where the radar shows them: at r - beta * v_r, v_r the radar's velocity along
                             # the ray (INS track). 0.049 s is Boreas' Navtech (utiasASRL steam_icp; the simulator's
                             # value); 0 = at the geometric range. A moving target's own velocity is not known, so only
                             # the ego motion is compensated. On data.val (line above, range 0.5 everywhere) 0 -> 0.049:
                             # 0.216/0.252/0.371 -> 0.225/0.264/0.381; with building 0.25: 0.396 -> 0.440
  accumulate_static_ms: 500.0  # vegetation and building also from every LiDAR scan within this time of the azimuth
                             # (static, so the INS poses place them; vehicles move: nearest scan only). 0 = off.
                             # Checked on data.val (`python bench/bev_label_quality.py --accumulate 0 250 500 1000`,
                             # labels vs radar truth, vegetation + building IoU): 0.395, 0.602, 0.623, 0.602
  static_vote: true          # per footprint cell, the static class with fewer accumulated points is dropped
                             # (outvotes one scan's segmenter errors; bench/bev_label_quality.py)
  vote_window_ms: 8000.0     # ... and a drawn static point is dropped when, over every LiDAR scan within this time of
                             # the radar scan (ms), its world cell of vote_cell_m holds more points of the other static
                             # class (0 = off). Labels vs the radar truth on data.val (`python bench/bev_label_quality.py
                             # --accumulate 500 --vote-window 0 4000 8000 16000 --vote-cell 0.5 1 2 --range-behind
                             # 0/0.5/0`), vegetation / building IoU: off 0.276/0.440; 4 s (2 m) 0.323/0.454; 8 s
                             # 0.322/0.449 (0.5 m), 0.328/0.452 (1 m), 0.334/0.456 (2 m), 0.336/0.456 (3 m), 0.333/0.459
                             # (4 m); 16 s (2 m) 0.336/0.457. The network trained on them, two seeds (train.seed 0 / 1),
                             # on data.val (`python bench/eval_model.py --truth`), vehicle / vegetation / building IoU vs
                             # the radar truth: off 0.267/0.387/0.450 and 0.197/0.370/0.456 (mean over classes 0.355);
                             # 8 s / 2 m 0.261/0.299/0.473 and 0.278/0.370/0.499 (0.364): vegetation lower (its seeds
                             # scatter by 0.071), vehicle and building higher. Vs its labels: off 0.392/0.321/0.520 and
                             # 0.404/0.329/0.521; 8 s 0.373/0.370/0.535 and 0.402/0.381/0.542. (The simulated segmenter
                             # draws its errors anew for every scan, the case the vote suits best; a real network
                             # repeats some of its mistakes from one viewpoint to the next)
  vote_cell_m: 2.0           # side of those world cells (m; ground plane): 2 m, where the label figures above level off
  compress_level: 1          # zstd level of bev.zarr (1: fast, nearly as small on sparse labels)

train:
  seed: 0                    # seeds the initial weights and the window sampling
                             # The seed alone moves data.val IoU (python bench/eval_model.py --truth), vehicle/vegetation/
                             # building, vs labels: seed 0 0.392/0.321/0.520, seed 1 0.404/0.329/0.521 (their mean
                             # probability 0.404/0.330/0.525); vs the radar truth 0.267/0.387/0.450 and 0.197/0.370/0.456:
                             # differences of that size between two settings are noise
  lr: 1.0e-3                 # AdamW peak learning rate (the paper: 1e-4). Chosen on data.val: train each candidate
                             # (`dvc exp run -S train.lr=1e-4`, or `python -m stages.train --params P --out-dir M`),
                             # then `python bench/eval_model.py M1 M2 ...`. Rechecked with the current labels, val IoU
                             # vehicle/vegetation/building (mean): 3e-4 0.250/0.213/0.232 (0.232), 1e-3 0.225/0.195/
                             # 0.314 (0.245), 3e-3 0.269/0.189/0.248 (0.235)
  weight_decay: 1.0e-6       # AdamW weight decay (paper)
  beta1: 0.9                 # AdamW beta1 (paper)
  beta2: 0.999               # AdamW beta2
  width: 8                   # channels of the first U-Net level, doubling per level
  depth: 3                   # U-Net levels (azimuths and windows must be multiples of 2**depth)
  epochs: 16                 # epochs (a checkpoint after each; a rerun resumes from the last)
  steps_per_epoch: 100       # optimiser steps per epoch (16 x 100 steps: about 6 min on 2 cores). A bigger budget
                             # gains little on data.val, IoU vehicle/vegetation/building (python bench/eval_model.py):
                             # as set 0.353/0.279/0.504; epochs 32 0.365/0.294/0.518 (12 min); width 16 0.366/0.294/
                             # 0.521 (11 min). Kept: twice the training time would take make repro past 25 min
  batch_size: 8              # range windows per step, summed over all processes
  window_bins: 64            # training window along range, in pooled bins, inside LiDAR range
                             # (128 with batch_size 4, the same bins per step: data.val vs labels 0.372/0.324/0.523, vs
                             # the radar truth 0.283/0.283/0.496, vegetation lost: kept 64)
  focal_weight: 1.0          # loss = focal_weight * focal + dice_weight * dice (the paper: 1 + 1; SPEC: neither
  dice_weight: 1.0           # alone works). 0 turns one off: the focal-only / dice-only ablations
  focal_alpha: 0.25          # focal loss weight of positives (negative disables). On data.val (bench/eval_model.py),
                             # IoU vehicle/vegetation/building: 0.25 0.353/0.279/0.504, 0.5 0.341/0.282/0.510, off
                             # 0.356/0.284/0.515; kept, as no setting moves any class by more than 0.012
  focal_gamma: 2.0           # focal loss exponent
  val_fraction: 0.15         # only while data.val is empty: last fraction of each training sequence validates
  val_scans: 8               # validation scans per epoch (evenly spaced)
  threads: 2                 # torch threads of the training process: a result setting, since the threads split
                             # the convolutions' sums (1 and 2 threads train other weights). 0 = the machine's cores,
                             # whose model then depends on the machine (README "Reproducible on other machines")
  foreground_fraction: 0.5   # share of windows placed around a labelled bin (class-balanced; the rest uniform)
  lr_schedule: cosine        # constant | cosine (decay to lr / 100 over all steps; needed with the higher lr)
  warmup_steps: 50           # linear learning-rate warm-up steps

segment_radar:
  window_bins: 424           # sliding window along range (pooled bins), over the whole range (840 = 2 windows)
  overlap: 0.02              # fraction of each window shared with the next (blended; 8 bins at 424)
  batch: 8                   # windows per forward pass
  threads: 1                 # torch threads per process (compute.workers processes, one shard of 16 scans per task).
                             # With 1 the masks do not depend on the number of processes (a test checks); more threads
                             # split the convolutions' sums and change the probabilities' last bits. 0 = cores / processes
  precision: float32         # float32 (as trained; TorchScript-frozen) | bfloat16 (CPU autocast: faster on CPUs with
                             # bf16 units, probabilities change by a few thousandths; bench/bench_radarseg.py)
  compress_level: 1          # zstd level of radar_seg.zarr
  threshold: 0.5             # class probability above which a bin counts as that class (the IoU tables only). Checked
                             # on data.val by `python bench/tune_class_threshold.py`: every class's IoU is within
                             # 0.005 of its best over 0.2-0.8 (vehicle 0.353 vs 0.357 at 0.2, vegetation 0.279 vs
                             # 0.279 at 0.4, building 0.504 vs 0.509 at 0.3): not a lever
  mask_threshold: 0.5        # ... and stays in the masked radar images odometry reads (null: threshold). Chosen on
                             # data.val by `python bench/tune_mask_threshold.py --variant only_building_imu --grid
                             # mask_threshold=0.5,0.7` (then 0.8,0.9) with the model trained with the rain drive:
                             # drift of only_building_imu 0.3 0.2085, 0.5 0.1985, 0.7 0.1770, 0.8 0.1797, 0.9 0.1919 %
                             # (the model trained without it: 0.1 0.2157, 0.3 0.1817, 0.5 0.1897, 0.7 0.1966 %)
                             # Rechecked with the Doppler/thin-wall labels' model (same command, 0.5,0.7,0.9): 0.2137,
                             # 0.2073, 0.2154 %: 0.7 kept
                             # With the vote-label model (render_bev.vote_window_ms 8000), --only mask_threshold, drift of
                             # only_building_imu at 0.3 / 0.5 / 0.7 / 0.9: 0.1983 / 0.1966 / 0.2084 / 0.2097 %; the second
                             # seed's model (train.seed 1, --model-dir) 0.3 / 0.5 / 0.7: 0.2110 / 0.2083 / 0.2102 %: both
                             # best at 0.5, so 0.5
  mask_dilate_m: 0.0         # widen each kept run of bins by this along range (m), so a wall's returns spread around
                             # its thin predicted line stay. On data.val (`python bench/tune_mask_threshold.py --only
                             # mask_dilate_m --grid mask_dilate_m=0,0.25,0.5,1.0`), only_building_imu drift: 0 0.2073,
                             # 0.25 0.2158, 0.5 0.2053, 1.0 0.1995, 1.5 0.2047 %: no trend above the 0.25 step's noise
                             # (one drive), so off
  variants:                  # masked radar image -> classes whose bins are kept (others zeroed)
    none_removed: [vehicle, vegetation, building]
    vehicle_removed: [vegetation, building]
    only_building: [building]

evaluate_segmentation:
  weather_sequences: [boreas-2024-06-07-11-20]  # test sequences recorded in rain/snow, reported separately
  overlay_scans: 3           # overlay PNGs (radar, prediction, labels) per test sequence

odometry:                    # run_odometry: CFEAR-3 (Boreas defaults, SPEC §4)
  out_dir: data/odometry     # writes <out_dir>/<variant>/<sequence>.txt (+ <sequence>/ with log and exports)
  raw_variants: [cfear3, imu]                 # variants on the raw radar (no segmentation needed)
  semantic_variants: [none_removed, vehicle_removed, only_building, none_removed_imu, vehicle_removed_imu, only_building_imu]  # on segment_radar's masked radar
  workers: 0                 # processes running one stage's variants in parallel (0: every core; default per issue 14,
                             # all cores). Results are byte-identical for any value (a test)
  k: 12                      # strongest returns kept per azimuth (40 on Oxford)
  z_min: 60                  # minimum power of a kept return, raw 0-255 scale
  min_range_m: 2.5           # returns nearer than this are ignored
  resolution_m: 3.0          # surface-point grid resolution r (m)
  min_points: 6              # neighbours a surface point needs
  max_condition: 100000.0    # largest covariance condition number of a valid surface point
  keyframes: 10              # keyframes registered against
  keyframe_dist_m: 1.5       # new keyframe after this translation ...
  keyframe_rot_deg: 5.0      # ... or this rotation
  motion_compensation: true  # de-skew each point with the motion (constant velocity over the sweep)
  compensation_passes: 2     # de-skew + register this many times per scan (2: again with the new motion)
  cost: p2l                  # p2l point-to-line | p2d point-to-distribution
  loss: cauchy               # robust loss: huber | cauchy | none
  loss_scale: 0.1            # robust loss scale (m)
  radius_m: 2.0              # association radius (m) ...
  radius_first_m: 4.0        # ... in the first round
  max_normal_angle_deg: 30.0 # associated normals must agree within this angle
  max_rounds: 8              # re-association rounds at most
  iterations_per_round: 4    # Levenberg-Marquardt iterations per round
  gyro_prior: window         # what the gyro prior constrains (pipeline/odometry/cfear.py): scan = the heading increment
                             # from the previous scan (the registration's yaw errors pile up), window = the increment
                             # since the oldest keyframe, heading = the gyro's heading since the first scan
  gyro_sigma_rad: 0.0003     # std of that prior (rad). Chosen on data.val (boreas-2024-06-08-15-30, 820 m rain) by
                             # `python bench/tune_gyro.py --rounds 2`, then `--only gyro_sigma_rad --grid
                             # gyro_sigma_rad=0.00002,0.0001,0.0003`: imu variant drift % / final yaw error deg:
                             # scan 0.005 (the old setting) 0.307 / +0.99; window 0.005 0.239 / +0.32; heading 0.005
                             # 0.238 / +0.10; window 0.002 0.220 / +0.15, 0.001 0.216 / +0.12, 0.0005 0.2158 / +0.11,
                             # 0.0003 0.2154 / +0.10, 0.0001 and 2e-5 0.2154 / +0.10 (a plateau below 3e-4: the
                             # tactical gyro fixes the yaw; any mode gives it there, scan 1e-4 0.2155 / +0.10).
                             # cfear3 (no gyro) on val: 0.392 % / +1.44 deg. Tuned for this tactical gyro: a gyro
                             # whose bias is not removed (MEMS, ~0.002 rad/s) needs it chosen again (docs/odometry.md)
  gyro_bias_from_start: true # estimate the gyro bias over a stationary start (else 0)
  gyro_min_still_s: 1.0      # a stationary start must last this long to give a bias
  gyro_bias_prior_rps: 1.5e-5  # std of the gyro's yaw bias, from its grade (Applanix POS LV: a few deg/h =
                             # 1.5e-5 rad/s; MEMS: ~0.002). Shrinks the stationary-start mean by its noise. The
                             # registration never feeds the bias (null: the plain mean)
  max_speed_mps: 40.0        # registration beyond these limits is rejected for the prior
  max_yaw_rate_rps: 2.0      # (rad/s)
  max_accel_mps2: 20.0       # change of velocity against the constant-velocity prediction
  saturated_row_fraction: 0.5   # an azimuth is saturated if this fraction of its bins exceed z_min
  saturated_scan_fraction: 0.5  # a scan is saturated (degraded) if this fraction of azimuths are
  gap_factor: 1.5            # a time step longer than this times the scan period is a gap (degraded)
  min_surfels: 10            # fewer surface points than this: degraded, continue on the prior

evaluate_odometry:           # KITTI drift of every variant over data.test
  variants: [cfear3, none_removed, vehicle_removed, only_building, imu, none_removed_imu, vehicle_removed_imu, only_building_imu]  # table rows in order
  step: 4                    # a segment starts every `step` frames (4 for radar)
  planar: true               # 2-D errors (radar)
  baseline: cfear3           # improvement is measured against this variant
  best: only_building_imu    # the variant whose gain Fig. 10 shows
  mse_variant: only_building # masked radar compared with raw radar (k-strongest MSE) in Fig. 10
  metrics_path: data/metrics/odometry.json
  report_dir: data/reports/odometry   # table2.md, trajectories/<seq>.png, fig10_mse.png, fig10.json

report:                      # the last stage: headline metrics + the paper's tables beside ours
  metrics: results/metrics.json   # headline figures, nested (git-tracked: `dvc exp show`, `dvc metrics diff`)
  markdown: results/report.md     # the report (git-tracked; pictures linked from data/reports)
  html: data/reports/report.html  # the same, one self-contained file (pictures embedded)
  segmentation_dir: data/reports/segmentation  # evaluate_segmentation's overlay pictures
  overlays: 1                # radar/prediction overlays shown per test drive
build_map:                   # OSM buildings -> wall segments for localization (pipeline/localization/map.py)
  osm: "{raw_dir}/map.osm"   # map file per sequence ({raw_dir}, {sequence} filled in): the synthetic world writes one
                             # <raw_dir>/map.osm for all drives; real data: "{raw_dir}/{sequence}/map.osm" (radseg fetch_map)
  out_dir: data/work/map     # writes <out_dir>/<sequence>.npz (WallMap) and <out_dir>/<sequence>/summary.json, config.json
  crs: EPSG:32617            # metric map frame: UTM 17N, the frame of Boreas' applanix easting/northing (Toronto)
  party_wall_tol_m: 0.5      # an edge run along by another outline within this distance is a party wall (dropped, as in
                             # Radar-OSM); half the ~1 m precision of OSM outlines; chosen from the map alone (no drive):
                             # on the default synthetic map it cuts 4 walls (33.1 m) where roof-traced outlines were
                             # shifted against a neighbour's
  party_wall_angle_deg: 5.0  # ... and within this angle of antiparallel (OSM outlines of one shared wall agree to a few deg)
  min_wall_m: 1.0            # drop walls (and pieces left by party walls) shorter than this: below OSM's ~1 m precision
                             # and the 1.2 m simplification of the synthetic map; drops 1 piece of the default synthetic map
  inner_rings: false         # courtyards (inner rings) give no walls, as Radar-OSM (outer rings only)
  fetch_margin_m: 200.0      # radseg fetch_map: margin (m) around the trajectory's bounding box (radar range ~150 m + slack)
localization:                # localize_osm: radar vs the OSM wall map (Hong et al. 2023 + the paper's continuity weighting)
  out_dir: data/localization # writes <out_dir>/<variant>/<seq>.tum, <seq>.txt and <seq>/ (log.csv, config.json)
  odometry_dir: data/odometry  # reads <odometry_dir>/<variant's odometry>/<seq>.txt (run_odometry)
  semantic_source: only_building  # semantic points: peaks of segment_radar's masked/<this> radar (building class)
  map_margin_m: 50.0         # the dead-reckoned trajectory must lie within the walls' bounds grown by this (else an error)
  variants: [odometry_only, hong, hong_continuity, hong_pose_only, hong_pose_only_continuity, hong_radar_osm,
             semantic_data, semantic_odometry, semantic_odometry_pose_only]  # the DVC matrix: Table 5's rows, and
                             # the filter ablation's pose-only rows (Radar-OSM's EKF, the filter the paper compared in)
  definitions:               # features: none (dead reckoning) | peaks (raw radar) | semantic (building radar)
    odometry_only: {features: none, odometry: cfear3, continuity: false}       # the floor a map must beat
    hong: {features: peaks, odometry: cfear3, continuity: false}               # Hong et al. 2023 baseline
    hong_continuity: {features: peaks, odometry: cfear3, continuity: true}     # ablation: continuity alone
    hong_pose_only:                                                            # ablation: Radar-OSM's EKF holds the
      {features: peaks, odometry: cfear3, continuity: false,                   # pose alone: no map-offset, building
       filter: {offset_init_sigma_m: 0.0, building_sigma_m: 0.0,               # or heading-bias states (the noise
                heading_bias_sigma_rad_m: 0.0}}                                # below)
    hong_pose_only_continuity:                                                 # ... with the continuity weighting:
      {features: peaks, odometry: cfear3, continuity: true,                    # the paper's ablation in the filter
       filter: {offset_init_sigma_m: 0.0, building_sigma_m: 0.0,               # the paper improved on
                heading_bias_sigma_rad_m: 0.0}}
    hong_radar_osm:                                                            # Hong as published: the pose-only
      {features: peaks, odometry: cfear3, continuity: false,                   # EKF with Radar-OSM's own noise (SPEC
       filter: {offset_init_sigma_m: 0.0, building_sigma_m: 0.0,               # §5): Q = diag(0.4 m^2, 0.17 m^2,
                heading_bias_sigma_rad_m: 0.0, q_longitudinal_m2: 0.4,         # 0.017 rad^2), sigma 0.8 m,
                q_lateral_m2: 0.17, q_yaw_rad2: 0.017, sigma_lateral_m: 0.8,   # heading sigma 0.1 rad, no
                sigma_yaw_rad: 0.1, normal_yaw_sigma_rad: 0.0}}                # heading from the normals
    semantic_data: {features: semantic, odometry: cfear3, continuity: true}    # paper: semantic points + continuity
    semantic_odometry: {features: semantic, odometry: only_building_imu, continuity: true}  # + semantic odometry
    semantic_odometry_pose_only:                                               # the paper's method in Radar-OSM's
      {features: semantic, odometry: only_building_imu, continuity: true,      # pose-only EKF: against
       filter: {offset_init_sigma_m: 0.0, building_sigma_m: 0.0,               # hong_pose_only, the paper's claim;
                heading_bias_sigma_rad_m: 0.0, sigma_lateral_by_features_m: {}}}  # {}: hong_pose_only's sigma_lateral_m,
                                                                               # not the semantic one (it follows it)
  deskew:                    # each feature point moved to where it lay at the scan's time (our addition; CFEAR-3 does the
                             # motion part for odometry). Physics of the sensor, not tuned: a Navtech sweep lasts 0.25 s
                             # and its chirp couples range and Doppler. On a flawless map, registrations from the INS pose
                             # on data.val (bench/localization_deskew.py) are off by longitudinal / lateral / heading
                             # mean +0.133 m / -0.038 m / -0.415 deg, rms 0.466 m / 0.220 m / 0.599 deg without, and
                             # -0.015 m / -0.015 m / -0.032 deg, rms 0.150 m / 0.121 m / 0.226 deg with both
    motion: true             # a point measured at its azimuth's time dt after the scan's time is moved by the odometry's
                             # motion over dt (velocity from the scans before and after, constant over the sweep)
    doppler_beta_s: 0.049    # a return shows at r - beta * v_r (v_r the radar's velocity along the ray): moved back out
                             # by beta * v_r. Boreas' Navtech: 0.049 s (utiasASRL steam_icp), = simulate.radar's; 0: off
                             # (a radar without the coupling, e.g. Oxford's, if its data shows none)
  peaks:                     # per-azimuth peaks; all Radar-OSM's published values (SPEC §5)
    prominence: 10.0         # scipy prominence (raw 0-255), window +-min_spacing_m
    min_spacing_m: 4.0       # no higher bin within this distance on the beam
    max_per_beam: 30         # strongest peaks kept per azimuth
    min_intensity: 50.0      # absolute intensity gate
    std_factor: 1.0          # above the beam's mean + 1 std
    min_range_m: 3.0         # first 3 m cleared
    max_range_m: 100.0       # beyond 100 m dropped
  surface:                   # oriented surface points over stacked scans
    stack_scans: 5           # Radar-OSM stacks five scans with the odometry
    cell_near_m: 5.0         # Radar-OSM's range-dependent grid: 5 m cells ...
    cell_far_m: 25.0         # ... to 25 m cells
    near_m: 30.0             # ... from 30 m range
    far_m: 140.0             # ... to 140 m
    cell_levels: 5           # our choice: the cell size quantised to 5 steps (5, 10, 15, 20, 25 m), one grid each
    min_points: 5            # Radar-OSM: >= 5 points per cell
    max_flatness: 0.45       # a cell is wall-like when sqrt(l_min/l_max) stays under this (our choice; tuned, below)
  registration:
    max_distance_m: 2.0      # Radar-OSM: association < 2 m
    max_normal_angle_rad: 0.35  # Radar-OSM: normals within 0.35 rad
    loss: cauchy             # our choice (the issue allows Huber or Cauchy)
    loss_scale_m: 5.0        # our choice, tuned (below); above the 2 m association gate the Cauchy loss is ~quadratic
                             # (purpose-made drives shaped like the test drives preferred 3 at stop 25; at stop 30's
                             # settings 3/5 tie: data.val 0.5288/0.5304, purpose-made 0.6701/0.6698; docs/localization.md)
    building_loss_scale_m: 0.0  # > 0: a building-level Cauchy of this scale (our addition): each building's points are
                             # weighted by 1 / (1 + (|o| / scale)^2), o its outline's best-fitting shift at the step; 0: off.
                             # Stop 40 (before the deskew; held-out seeds 111-114 / 115-118, 4 maps, --score plain, 4 map
                             # variants) 0/0.5/1: 0.5548/0.5626/0.5584 and 0.5374/0.5422/0.5379 m, bounded 92/82/90 of 128
    rounds: 5                # re-association rounds (our choice, not tuned)
    iterations: 3            # Gauss-Newton steps per round (our choice, not tuned)
    min_associations: 6      # fewer associated surface points: no registration, odometry only (our choice)
    min_eigen_ratio: 0.05    # Hessian direction < 5 % of the strongest (metres, radians x rms lever) is unobservable
    point_sigma_m: 0.5       # per-point wall-distance noise behind the Hessian covariance (our choice; tuned, below)
    lateral_starts_m: 0.0    # > 0: each scan is also registered from the prediction moved this far left and right, and
                             # the fit of the lowest loss counts (our option; 3 registrations a scan); 0: from the prediction
                             # only. Stop 42, 0/1.5, held-out drives (4 maps, --score plain, 4 map variants): seeds 111-114
                             # 0.4823/0.4801, 115-118 0.4446/0.4441, 141-144 0.5451/0.5433, 151-154 0.4773/0.4994 m (hong
                             # +7.5 % there): off
    coarse_distance_m: 0.0   # > max_distance_m: the first round associates within this radius, shrinking linearly to
                             # max_distance_m by the last (our option: a wider reach, the fine gate's fit); 0: every round
                             # at max_distance_m. Stop 43, held-out drives (4 maps, --score plain, 4 map variants), 0/3/4:
                             # seeds 111-114 0.4823/0.4898/0.5103, 141-144 0.5451/0.5530/0.5554 m; drive-maps with all
                             # four bounded 19/23/25 of 32, but hong_continuity below hong on 15/7/9 of 32: off
  filter:                    # SE(2) EKF in the map frame
    q_longitudinal_m2: 0.001 # process noise per 1.25 s, longitudinal (Radar-OSM: 0.4 m^2). Chosen on validation drives
                             # only (bench/tune_localization.py --map-draws 8, offset-removed mean error, all four map
                             # variants) 0.4/0.025/0.00625/0.001/1e-4: purpose-made drives 0.778/0.697/0.697/0.675/0.672,
                             # data.val 0.706/0.635/0.607/0.590/0.588; flat below 1e-3, so 1e-3. CFEAR-3's own
                             # longitudinal error grows ~0.01 m^2 per 1.25 s: registrations on a map of misplaced outlines
                             # pull along the street more than the odometry drifts (docs/localization.md, stop 28). For
                             # a worse odometry raise it to its own drift (bench/odometry_noise.py measures it).
                             # Stop 33 (building states, --score plain, data.val 8 maps) 3e-4/1e-3/3e-3/1e-2:
                             # 0.461/0.462/0.465/0.478 m: still flat below 1e-3
    q_lateral_m2: 0.01       # lateral (Radar-OSM: 0.17 m^2; CFEAR-3 drifts 0.005-0.03). Without the offset state below
                             # 0.01-0.3 were alike; with it, chosen on validation drives (--score plain, 8 maps):
                             # 1e-4/0.01/0.04/0.17: data.val 0.588/0.589/0.614/0.646 m, purpose-made drives
                             # 0.01/0.17 0.733/0.828 m; flat below 0.01, so 0.01. Stop 33 (building states)
                             # 0.003/0.01/0.03: data.val 0.460/0.462/0.475, purpose-made 0.602/0.590/- m: 0.01 stays
                             # Stop 46, at measurement sigma 0.4 / semantic 0.05, held-out drives only (4 maps, --score
                             # plain, 4 map variants) 0.01/0.03: seeds 141-144 0.4561/0.4569, 111-114 0.4310/0.4564 m
                             # (hong +7.4 % there): 0.01 stays
    q_yaw_rad2: 0.00001      # yaw: Radar-OSM's 0.017 rad^2 (7.5 deg per 1.25 s) let registrations on a map with roof
                             # traces turn the heading 4-10 deg off, and the pose then slid off the map with the odometry
                             # (bench/diag_localization.py). CFEAR-3's own yaw error grows 3-5e-6 rad^2 per 1.25 s on a
                             # purpose-made drive. Chosen on validation drives only (bench/tune_localization.py, 8 maps):
                             # purpose-made drives, hong + hong_continuity, offset-removed mean error 0.017/1e-4/1e-5:
                             # 6.479/1.317/0.879 m, runs losing the map (mean error > 5 m) 7/1/0 of 32 (docs/localization.md)
                             # Stop 35, at sigma_yaw_rad 0.2, 3e-6/1e-5/3e-5: data.val 0.4546/0.4496/0.4906, purpose-made
                             # 0.6119/0.5906/0.6032 m (--score plain, 4 map variants): 1e-5 stays
                             # Stop 46, at measurement sigma 0.4 / semantic 0.05, held-out drives only (4 maps, --score
                             # plain, 4 map variants) 1e-5/3e-5: seeds 141-144 0.4561/0.4598, 111-114 0.4310/0.4367 m
                             # (hong +1.5 / +1.7 %): 1e-5 stays
    q_yaw_by_odometry_rad2:  # q_yaw_rad2 of the variants predicting with these odometries. only_building_imu's heading
                             # (gyro prior) drifts 0.8-2.3e-8 rad^2 per 1.25 s, CFEAR-3's 2-5e-6 (bench/odometry_noise.py).
                             # Chosen on validation drives only, scoring semantic_odometry alone (bench/tune_localization.py
                             # --variants semantic_odometry --only filter.q_yaw_rad2, 8 maps), 1e-5/1e-6/1e-7: data.val
                             # 0.631/0.576/0.575 m, purpose-made drives 0.569/0.569/0.568 (docs/localization.md, stop 28)
      only_building_imu: 1.0e-7
    offset_init_sigma_m: 6.0 # the map's translation offset as a filter state (our addition): its prior sigma, m; 0: no
                             # offset state, Radar-OSM's EKF. Registrations measure the pose moved by the offset; from
                             # the true first pose the filter learns it. Chosen on validation drives only
                             # (bench/tune_localization.py --score plain: mean error against the INS, 4 map variants):
                             # 0/1.5/3/6/12: data.val (8 maps) 1.833/0.701/0.669/0.666/0.665 m, purpose-made drives
                             # (4 maps) 1.954/0.845/0.828/0.829 m (to 6); flat from 3, pooled 1:2 by drives 3 and 6
                             # tie, so 6 (docs/localization.md, stop 29)
    q_offset_m2: 0.0001      # random walk of that offset per q_period_s (m^2). Stop 29 (no building states yet)
                             # 1e-5/1e-4/1e-3/2.8e-3: data.val 0.667/0.665/0.654/0.646, purpose-made 0.828/0.828/0.830/-:
                             # 1e-3. Stop 42, with the building states taking each outline's own error, held-out drives
                             # only (bench/tune_localization.py --map-draws 4 --score plain --only filter.q_offset_m2, 4
                             # map variants) 1e-3/1e-4: seeds 111-114 0.4852/0.4823 (1e-5: 0.4821), 115-118 0.4461/0.4446,
                             # 131-134 0.4508/0.4513, 141-144 0.5480/0.5451 (1e-5: 0.5451), 151-154 0.4825/0.4773 m;
                             # semantic_odometry gains on all five (-0.9 to -3.0 %): 1e-4
    q_period_s: 1.25
    heading_bias_sigma_rad_m: 0.0  # the odometry's heading-rate bias (rad per metre driven) as a filter state (our
                             # option): its prior sigma; 0: no bias state. CFEAR-3 turns up to 1e-4 rad/m on straights
                             # at speed, with a sign that changes from drive to drive. 1e-4 with q_heading_bias 1e-9 made
                             # the held-out seeds 111-114 / 115-118 (4 maps, --score plain) worse: 0.6449 / 0.5633 against
                             # 0.6285 / 0.5507 m (semantic_odometry, gyro-aided, +13 % / +3 %; docs/localization.md stop 36)
    q_heading_bias: 0.0      # random walk of that bias per q_period_s ((rad/m)^2)
    q_distance_m: 0.0        # > 0: the three q_ above are per this many metres driven, not per q_period_s (our
                             # option); 0: per time, as Radar-OSM. CFEAR-3's yaw error variance grows with the distance
                             # per 1.25 s (1.4e-6/2.3e-6/5.2e-6/1.2e-5 rad^2 at 0-5/5-10/10-15/15-20 m, 8 validation
                             # drives), but 10 m (the same noise at 8 m/s) did not help: held-out seeds 111-114 / 115-118
                             # (4 maps, --score plain) 0.6354 / 0.5489 against 0.6285 / 0.5507 m per time (stop 36)
    sigma_lateral_m: 0.4     # measurement sigma (m) added to the registration's covariance in x and y (Radar-OSM: 0.8
                             # lateral); the variants whose features sigma_lateral_by_features_m names (below) take its
                             # value instead. The Hessian sees the points' noise, not the map's: outlines misplaced by 1-7 m
                             # per building, the same in scan after scan. With the building states below, re-chosen on
                             # validation drives only (bench/tune_localization.py --score plain, 4 map variants, building
                             # sigma 1) 0.8/1.2/1.6/2.4: data.val (8 maps) 0.500/0.494/0.497/0.507 m, purpose-made drives
                             # (4 maps) -/0.611/0.608/0.624 m; pooled 1:2 by drives 1.2/1.6 tie, so 1.6 (stop 30 without
                             # building states: 2.4; docs/localization.md, stop 31)
                             # Stop 35, at sigma_yaw_rad 0.2, 1.2/1.6/2.0: data.val 0.4612/0.4496/0.4537, purpose-made
                             # 0.5817/0.5906/0.5953 m; the sets disagree, pooled 1:2 a tie (0.5415/0.5436/0.5481): 1.6
                             # Stop 36, eight held-out drives (4 maps): 0.8/1.2/1.6/2.0 seeds 111-114 0.6258/0.6265/
                             # 0.6285/0.6321, seeds 115-118 -/0.5481/0.5507/0.5540 m: a plateau (0.4 %), 1.6 stays
                             # Stop 43, after the deskew and the normals' heading (registrations from the prediction on a
                             # flawless map are off by 0.15 m, the filter at 1.6 by 0.37 m): held-out drives only (4 maps,
                             # --score plain, 4 map variants) 1.6/0.8/0.4/0.2: seeds 141-144 0.5451/0.5081/0.4840/0.4674,
                             # 111-114 0.4823/-/0.4577/0.4597; 1.6/0.4: 115-118 0.4446/0.4108, 131-134 0.4513/
                             # 0.4302, 151-154 0.4773/0.4144 m: every set gains 5-13 % at 0.4. 0.2 is -1.5 % more on two
                             # sets but Hong +5 % on 111-114, run on two sets only: 0.4. Stop 45, Hong alone (pooled over
                             # the five sets above) 0.3/0.4/0.5: 0.4687/0.4665/0.4692 m: 0.4 is the raw peaks' own best
    sigma_lateral_by_features_m:  # sigma_lateral_m of the variants registering these features (our option; a variant's
                             # own filter values still win): the building radar's points lie on the walls, the raw
                             # peaks' include clutter and vehicles. Stop 45, held-out drives only (4 maps, --score plain,
                             # pooled over seeds 111-118, 131-134, 141-144, 151-154), semantic 0.4/0.3/0.2/0.1/0.05:
                             # semantic_data 0.4194/0.4092/0.4017/0.3942/0.3908, semantic_odometry 0.3818/0.3733/0.3659/
                             # 0.3595/0.3566 m (to 0.1 better on every set at each step; 0.05 on four of five); all four
                             # map variants bounded together on 44/43/43/41/42 of 80 drive-maps; 0.025: 0.3894/0.3555
                             # (-0.3 %), 42 bounded: flat below 0.05, so 0.05. Chosen with the building states:
                             # semantic_odometry_pose_only opts out ({} in its definition) and takes sigma_lateral_m
      semantic: 0.05
    building_sigma_m: 1.0    # each registered building's own outline shift as a filter state (our addition): its prior
                             # sigma, m; 0: no building states. A map's error belongs to each building and repeats in
                             # every scan that sees it. Chosen on validation drives only (--score plain, 8 / 4 maps):
                             # at measurement sigma 2.4, 0/1/2/4: data.val 0.530/0.507/0.519/0.590 m, purpose-made
                             # 0.670/0.624/0.626/- m; at 1.2, 0.5/1/2: data.val 0.524/0.494/0.505 (docs/localization.md)
                             # Stop 48, at measurement sigma 0.4 / semantic 0.05, held-out seeds 141-144 (4 maps, --score
                             # plain, 4 map variants) 1.0/1.5: 0.4524/0.4702 m (every variant worse): 1.0 stays
    building_memory_scans: 2000 # a building state is marginalised out 2000 scans (500 s) after its last registration.
                             # Chosen on validation drives only (--score plain, 4 map variants; stops 32, 33 in
                             # docs/localization.md) 20/60/200/400: data.val (8 maps) 0.497/0.489/0.472/0.472 m,
                             # purpose-made (4 maps) 0.608/0.608/0.602/0.595 m (reach 1); at reach 0.5, 200/2000:
                             # data.val 0.462/0.462, purpose-made 0.598/0.590 (a drive that returns to its buildings
                             # after 50 s gains; a building never used again changes nothing while it stays). A 1250 m
                             # drive then holds ~80 building states per scan, at most ~140 (the EKF is O(n^2) in them)
    building_store: true     # keep a marginalised building's learnt shift (mean, marginal covariance) and give it back
                             # as its prior when the drive returns to it: the state stays bounded on long drives. At
                             # memory 200, false/true: data.val 0.462/0.462 (no building returns), purpose-made
                             # 0.598/0.591 m, most of memory 2000's gain (stop 33). At 2000 nothing is stored on these
                             # drives. On a 5 km validation drive (stop 35) memory 2000 equals keeping every state
                             # (0.6232 m both); at memory 100 store on/off 0.6995/0.6918 (its lost correlations cost)
    building_moves_walls: false  # register against each building state's walls moved back by its estimated shift
                             # (stop 32): data.val 0.497 against 0.497 m, purpose-made 0.616 against 0.608: off
    sigma_yaw_rad: 0.2       # heading sigma (rad) added to the registration's covariance (Radar-OSM: 0.1). Stop 35, chosen
                             # on validation drives only (--score plain, 4 map variants) 0.03/0.05/0.1/0.2/0.4: data.val
                             # (8 maps) 0.5053/0.4823/0.4555/0.4496/0.4506, purpose-made (4 maps) 0.6687/0.6282/0.5913/
                             # 0.5906/0.5923 m, pooled 1:2 best at 0.2; 0.1/0.2 on the seven held-out drives (seeds
                             # 103-109): 0.6510/0.6417 and 0.6605/0.6533 m (docs/localization.md, stop 35)
    normal_yaw_sigma_rad: 0.05 # each registration also measures the heading from its points' normals against their
                             # walls' (the median turn, our addition), this sigma (rad) added to its standard error: a
                             # misplaced outline is moved, not turned, so the walls' directions hold where their
                             # positions mislead; 0: off. Stop 37, held-out drives only (--score plain, 4 map variants,
                             # 4 maps) 0/0.02/0.05/0.1: seeds 111-114 0.6285/0.6008/0.5547/0.5690, seeds 115-118
                             # 0.5507/0.5766/0.5374/0.5318 m, pooled 0.5896/0.5887/0.5461/0.5504: 0.05. Stop 40, with
                             # the deskew, 0.02/0.05/0.1: 0.5373/0.5028/0.5101 and 0.5169/0.4587/0.4417 m, pooled
                             # 0.5271/0.4808/0.4759; the sets disagree on 0.05 vs 0.1, so 0.05 stays
    init_sigma_m: 0.5        # initial sigma about the first INS pose (our choice). Stop 41, with init_sigma_rad 0.002,
                             # 0.5/0.1 on seeds 141-144 (rain, traffic 1.2): 0.5480/0.5491 m: 0.5 stays
    init_sigma_rad: 0.002    # initial heading sigma (rad): 0.11 deg, a loose bound on a post-processed INS heading (Boreas'
                             # poses are centimetre-accurate). At 0.02 (1.1 deg, stop 40) the walls seen while the vehicle
                             # stands at the start turned a gyro-aided heading 1.4 deg off. Held-out drives only
                             # (bench/tune_localization.py --map-draws 4 --score plain --only filter.init_sigma_rad, 4 map
                             # variants) 0.02/0.002: seeds 111-114 0.5028/0.4852, 115-118
                             # 0.4587/0.4461, 131-134 (rain) 0.4636/0.4508, 141-144 (rain, traffic 1.2) 0.5865/0.5480 m
                             # (0.005 there: 0.5601); made after the choice, 151-154 (clear, vegetation 0.8) 0.5068/0.4825.
                             # Bounded runs fall 231 -> 219 of 320: the first halves gain more
    gate_m: 4.5              # a registration moving the pose more than this (or gate_rad) is rejected and logged (our
    gate_rad: 0.2            # choice, tuned below: 4.5 and 6 m alike, 3 m a little worse; a gate under the map's own
                             # misplacement keeps the filter off the map, see bench/tune_localization.py)
  continuity:                # the paper's continuity weighting (values ours). All the settings above marked "tuned" and
                             # these three were chosen on data.val by `python bench/tune_localization.py --map-draws 3`
                             # (score: mean error with the drive's constant offset removed, over hong, hong_continuity,
                             # semantic_data, semantic_odometry and three draws of the synthetic map with roof traces):
                             # 0.9660 m at the former values (loss_scale 3, flatness 0.3 -> 0.45 and gate 3 -> 4.5 taken
                             # from a first one-map search), 0.9465 m at these; loss_scale 2/3/5: 1.0766/0.9660/0.9465 m,
                             # max_flatness 0.3/0.45/0.6: 2.1141/0.9465/1.0696 (hong loses the map at 0.3), gate 3/4.5/6:
                             # 0.9586/0.9465/0.9465, down_weight 0.2/0.5/1: 0.9474/0.9548/0.9465, bonus 0/1/1.5 alike
                             # (0.9465: continuity changed no association). On the map without roof traces (stop 24):
                             # loss_scale 0.5 -> 3 and the weights off, point_sigma 0.25-1 alike; up_weight 2/4 worse on
                             # both maps: the weights are off, the association bonus stays. reach_m (stop 26) was chosen
                             # on data.val and the purpose-made drives of bench/sim_localization_drives.py (3 maps each,
                             # pooled by drive count): reach 0/1/2/4: 0.9014/0.8496/0.8653/0.9196 m; at reach 1 bonus
                             # 0.5-2 alike, up_weight 1/2/3 0.8496/0.8508/0.8534, loss_scale 3 on the purpose drives
                             # 0.7954 vs 0.8000 but 0.9737 vs 0.9369 on data.val: 5 stays (docs/localization.md)
    memory_scans: 8          # a wall stays tracked 8 scans (2 s) after its last use
    confirm_scans: 3         # a wall becomes a track once registrations used it in 3 scans, each within memory_scans
                             # of the one before (the paper tracks walls "after registering the first few frames").
                             # Stop 34 (--score plain, 4 map variants) 1/3/5: data.val (8 maps) 0.4624/0.4555/0.4546,
                             # purpose-made (4 maps) 0.5971/0.5914/0.5968, pooled 1:2 0.5522/0.5461/0.5494 m: 3.
                             # hong_continuity 1/3 there: 0.4777/0.4676 and 0.6760/0.6367 (hong 0.4717 and 0.6465).
                             # Held out, 3 more purpose-made drives (seeds 103-105): 0.6568/0.6510/0.6530, 3 again.
                             # At confirm 3 reach_m 0/0.5/1 pooled 1:2:3 over the six drives: 0.5993/0.5985/0.6048
                             # Stop 35, 4 more held-out drives (seeds 106-109): hong_continuity 0.6908 against hong
                             # 0.7035; over all ten validation drives -0.7 %, better in 24 of 44 runs
    up_weight: 1.0           # weight of a point on a tracked wall seen from the same side (1: no up-weighting).
                             # Stop 45, at reach 0 / down 0.3, held-out drives only (five sets, 4 maps, --score plain)
                             # 1/2: hong_continuity 0.4663/0.4663 m (below Hong on 42/36 of 80 drive-maps), semantic_data
                             # +1.8 %, semantic_odometry +0.9 % at 2: 1
    down_weight: 0.3         # weight of a point whose side contradicts its wall's track (1: no down-weighting).
                             # Stop 44, at reach 0, held-out drives only (4 maps, --score plain) 1/0.3: pooled over the
                             # five sets (seeds 111-118, 131-134, 141-144, 151-154) hong_continuity 0.4666/0.4663 m
                             # (Hong 0.4665; below it on 18/42 of 80 drive-maps), semantic_data 0.4208/0.4194,
                             # semantic_odometry 0.3827/0.3818;
                             # every set's semantic variants gain 0-0.5 %: 0.3
    bonus_m: 1.0             # association: a tracked same-side wall counts 1 m nearer (contradicting: 1 m further)
    side_of: points          # a track's side: points, the majority side of the points registered to it (a wall ahead
                             # then weighs its minority side's points down); wall, the side of the wall's segment
                             # from the vehicle, none for a wall across the heading line (no weighting). Stop 48,
                             # held-out drives only (4 maps, --score plain) points/wall: hong_continuity seeds 141-144
                             # 0.4831/0.4817, 151-154 0.4538/0.4542 m; 4-variant means 0.4524/0.4523, 0.4140/0.4140:
                             # a wash, points stays
    reach_m: 0.0             # a tracked wall seen from its own side stays a candidate this far beyond max_distance_m.
                             # Stop 44, at the 0.4 m measurement sigma, held-out drives only (4 maps, --score plain)
                             # 0.5/0.25/0: hong_continuity against Hong, pooled over those five sets, +2.3/-/+0.0 %
                             # (0.25 on two sets: +0.9 %, 0.5 there +2.1 %); semantic_data 0.4291 -> 0.4208, semantic_odometry
                             # 0.3848 -> 0.3827 m at 0; 4-variant means 0.5 -> 0 seeds 111-114 0.4577/0.4506, 115-118
                             # 0.4108/0.4093, 131-134 0.4302/0.4257, 141-144 0.4840/0.4787, 151-154 0.4144/0.4066: 0.
                             # Before (sigma 1.6):
                             # Stop 32 (building memory 60, --score plain, 8 maps) reach 1/0.5: data.val 0.489/0.482 m;
                             # at memory 200 data.val 0.472/0.462, purpose-made 0.602/0.598 m. continuity.memory_scans
                             # 8/20 and up_weight 1/2 at reach 0.5: 0.482/0.482 and 0.482/0.484 m on data.val
                             # At memory 200 reach 0/0.25/0.5: data.val 0.455/0.458/0.462, purpose-made 0.603/-/0.598;
                             # pooled 1:2 0 and 0.5 tie (0.554/0.553), so 0.5 (at 0 the weighting changes no association)
                             # (stop 30, with the offset state, --score plain: 0/1/2 data.val 0.511/0.530/0.548,
                             # purpose-made 0.675/0.670/0.678, pooled 1:2 0.620/0.623/0.634: a tie, 1 stayed)

evaluate_localization:       # position error of every localization variant over data.test (Table 5)
  baseline: hong             # improvement measured against this variant
  best: semantic_odometry    # the paper's full method
  metrics_path: data/metrics/localization.json
  report_dir: data/reports/localization   # table5.md, error_<seq>.csv (DVC plots), trajectories/<seq>.png
