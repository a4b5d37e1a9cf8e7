# radseg parameters: one section per stage, validated by pipeline/config.py (unknown keys are errors).
# Change a value here (or `dvc exp run -S section.key=value`) and `dvc repro` reruns what depends on it.

data:
  raw_dir: data/raw          # one Boreas-layout folder per sequence
  work_dir: data/work        # per-sequence zarr stores written by the stages
  dataset: boreas            # boreas | oxford
  sequences: []              # every sequence the pipeline runs on
  train: []                  # training split (subset of sequences)
  test: []                   # test split (subset of sequences)

odometry:                    # run_odometry: CFEAR-3 (Boreas defaults, SPEC §4)
  out_dir: data/odometry     # writes <out_dir>/<variant>/<sequence>.txt (+ <sequence>/ with log and exports)
  raw_variants: [cfear3, imu]                 # variants on the raw radar (no segmentation needed)
  semantic_variants: [none_removed, vehicle_removed, only_building, none_removed_imu, vehicle_removed_imu, only_building_imu]  # on segment_radar's masked radar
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
  gyro_sigma_rad: 0.005      # std of the gyro yaw prior (rad per scan)
  gyro_bias_from_start: true # estimate the gyro bias over a stationary start (else 0)
  gyro_min_still_s: 1.0      # a stationary start must last this long to give a bias
  gyro_bias_gain: 0.02       # then track the residual bias: per-scan gain of gyro minus registered turn (0: off)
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
