# radseg parameters: one section per stage, validated by pipeline/config.py (unknown keys are errors).
# Change a value here (or `dvc exp run -S section.key=value`) and `dvc repro` reruns what depends on it.

data:
  raw_dir: data/raw          # one Boreas-layout folder per sequence
  work_dir: data/work        # per-sequence zarr stores written by the stages
  dataset: boreas            # boreas | oxford
  sequences:                 # every sequence the pipeline runs on (simulated ones are defined in simulate.sequences)
    - boreas-2024-06-03-10-15
    - boreas-2024-06-04-14-30
    - boreas-2024-06-05-09-05
    - boreas-2024-06-06-16-45
    - boreas-2024-06-07-11-20
  train: [boreas-2024-06-03-10-15, boreas-2024-06-04-14-30, boreas-2024-06-05-09-05]  # training split
  test: [boreas-2024-06-06-16-45, boreas-2024-06-07-11-20]    # test split (the last one in rain)

simulate:
  world_seed: 7              # seed of the city (streets, buildings, trees, furniture); one city for all drives
  world_size_m: 600.0        # side of the square city (m)
  profile: default           # default | tiny (tiny replaces sensors and city size, for tests)
  workers: 2                 # processes simulating sequences in parallel
  sequences:                 # one drive each: Boreas-style name (sets the timestamps), seed, length, weather
    - {name: boreas-2024-06-03-10-15, seed: 11, route_length_m: 420.0, weather: clear, traffic_density: 1.0, vegetation_density: 1.0}
    - {name: boreas-2024-06-04-14-30, seed: 12, route_length_m: 420.0, weather: clear, traffic_density: 1.5, vegetation_density: 1.0}
    - {name: boreas-2024-06-05-09-05, seed: 13, route_length_m: 420.0, weather: fog, traffic_density: 0.7, vegetation_density: 1.2}
    - {name: boreas-2024-06-06-16-45, seed: 14, route_length_m: 420.0, weather: clear, traffic_density: 1.0, vegetation_density: 0.8}
    - {name: boreas-2024-06-07-11-20, seed: 15, route_length_m: 420.0, weather: rain, traffic_density: 1.2, vegetation_density: 1.0}
  lidar:
    beams: 32                # lasers; elevations span elevation_min_deg..elevation_max_deg, denser near horizontal
    azimuth_steps: 256       # firings per 0.1 s revolution (1.4 deg; with 32 beams keeps the dataset < 1.5 GB)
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
    compress_level: 6        # PNG compression of radar images (0-9)
  imu:
    rate_hz: 200.0           # samples per second (>= 100)
    gyro_bias_rps: 0.002     # std of the constant gyro bias per axis (rad/s)
    gyro_noise_rps: 0.001    # std of white gyro noise (rad/s)
    gyro_scale_error: 0.005  # std of the gyro scale-factor error
    accel_noise_mps2: 0.02   # std of accelerometer noise (m/s^2)
