# radseg pipeline. Each stage is one `radseg <stage>` CLI; `dvc repro` runs what changed.
stages:
  simulate:
    cmd: python -m stages.simulate --params params.yaml --out ${data.raw_dir}
    deps:
      - stages/cpu_pins.py   # the CPU code paths (every stage)
      - pipeline/sim
      - pipeline/io
      - stages/simulate.py
    params:
      - simulate
      - data.sequences
      - data.dataset
    outs:
      - ${data.raw_dir}

  index_raw:
    # content manifests of every raw sequence: the per-scan stages depend on these few small files, not on
    # the thousands of scan files (so `dvc status` walks the raw data once, not once per stage)
    cmd: python -m stages.index_raw
    deps:
      - stages/cpu_pins.py
      - stages/index_raw.py
      - pipeline/manifest.py
      - ${data.raw_dir}
    params:
      - data.raw_dir
      - data.work_dir
      - data.sequences
    outs:
      - ${data.work_dir}/manifest

  segment_ground:
    foreach: ${data.sequences}
    do:
      cmd: python -m stages.segment_ground --sequence ${item}
      deps:
        - stages/cpu_pins.py
        - stages/segment_ground.py
        - pipeline/lidar/ground.py
        - pipeline/lidar/fov.py
        - pipeline/store.py
        - ${data.work_dir}/manifest/${item}/lidar.json   # = the content of <raw_dir>/<seq>/lidar
        - ${data.raw_dir}/${item}/calib
      params:
        - data.raw_dir
        - data.work_dir
        - data.dataset
        - segment_ground
      outs:
        - ${data.work_dir}/ground/${item}.zarr

  label_lidar:
    foreach: ${data.sequences}
    do:
      cmd: python -m stages.label_lidar --sequence ${item}
      deps:
        - stages/cpu_pins.py
        - stages/label_lidar.py
        - pipeline/lidar/segmenters
        - pipeline/lidar/shape.py
        - pipeline/lidar/taxonomy.py
        - pipeline/io/semantickitti.py
        - pipeline/store.py
        - ${data.work_dir}/manifest/${item}.json   # = the content of <raw_dir>/<seq>
        - ${data.work_dir}/ground/${item}.zarr
      params:
        - data.raw_dir
        - data.work_dir
        - data.dataset
        - label_lidar
      outs:
        - ${data.work_dir}/labels_raw/${item}.zarr

  refine_labels:
    foreach: ${data.sequences}
    do:
      cmd: python -m stages.refine_labels --sequence ${item}
      deps:
        - stages/cpu_pins.py
        - stages/refine_labels.py
        - pipeline/lidar/refine.py
        - ${data.work_dir}/manifest/${item}/lidar.json
        - pipeline/store.py
        - ${data.work_dir}/ground/${item}.zarr
        - ${data.work_dir}/labels_raw/${item}.zarr
      params:
        - data.raw_dir
        - data.work_dir
        - data.dataset
        - refine_labels
      outs:
        - ${data.work_dir}/labels/${item}.zarr

  evaluate_labels:
    cmd: python -m stages.evaluate_labels
    deps:
      - stages/cpu_pins.py
      - stages/evaluate_labels.py
      - pipeline/lidar/metrics.py
      - pipeline/lidar/bev.py
      - pipeline/lidar/segmenters
      - pipeline/lidar/refine.py
      - ${data.work_dir}/manifest   # = the content of every raw sequence (reads groundtruth/)
      - ${data.work_dir}/ground
      - ${data.work_dir}/labels_raw
      - ${data.work_dir}/labels
    params:
      - data
      - label_lidar
      - refine_labels
      - evaluate_labels
    outs:
      - ${evaluate_labels.reports_dir}
      - ${evaluate_labels.metrics}       # per-sequence detail; the headline figures are in results/metrics.json

  render_bev:
    foreach: ${data.sequences}
    do:
      cmd: python -m stages.render_bev --sequence ${item}
      deps:
        - stages/cpu_pins.py
        - stages/render_bev.py
        - pipeline/radarseg/bev.py
        - pipeline/radarseg/se3.py
        - pipeline/radarseg/data.py
        - pipeline/radarseg/pipelining.py
        - pipeline/radarseg/render_sequence.py
        - pipeline/store.py
        - ${data.work_dir}/manifest/${item}.json
        - ${data.work_dir}/labels/${item}.zarr
      params:
        - data.raw_dir
        - data.work_dir
        - data.dataset
        - render_bev.range_pool
        - render_bev.min_range_m
        - render_bev.max_range_m
        - render_bev.max_gap_ms
        - render_bev.time_quantum_us
        - render_bev.label_azimuth_halfwidth_deg
        - render_bev.label_range_halfwidth_m
        - render_bev.label_range_behind_m
        - render_bev.accumulate_static_ms
        - render_bev.static_vote
        - render_bev.vote_window_ms
        - render_bev.vote_cell_m
        - render_bev.doppler_beta_s
        - render_bev.compress_level
      outs:
        - ${data.work_dir}/bev/${item}.zarr
  train:
    cmd: python -m stages.train
    deps:
      - stages/cpu_pins.py
      - stages/train.py
      - pipeline/radarseg/train.py
      - pipeline/radarseg/unet.py
      - pipeline/radarseg/losses.py
      - pipeline/radarseg/sliding.py
      - pipeline/radarseg/data.py
      - pipeline/radarseg/device.py
      - ${data.work_dir}/bev      # every sequence's BEV store; train reads those in data.train and data.val
    params:
      - data.train
      - data.val
      - train
    outs:
      - data/models/unet
      # the per-epoch checkpoints (data/models/unet_checkpoints) are deliberately not an output: a persistent
      # output turns DVC's run cache off, and switching back to earlier params would retrain
      - data/live/train/plots
      - data/live/train/metrics.json    # final epoch's figures; the headline ones are in results/metrics.json
  segment_radar:
    foreach: ${data.test}          # what odometry and evaluation read
    do:
      cmd: python -m stages.segment_radar --sequence ${item}
      deps:
        - stages/cpu_pins.py
        - stages/segment_radar.py
        - pipeline/radarseg/segment.py
        - pipeline/radarseg/sliding.py
        - pipeline/radarseg/pipelining.py
        - pipeline/radarseg/unet.py
        - pipeline/radarseg/device.py
        - pipeline/store.py
        - ${data.work_dir}/manifest/${item}/radar.json
        - data/models/unet
      params:
        - segment_radar
      outs:
        - ${data.work_dir}/radar_seg/${item}.zarr
  evaluate_segmentation:
    cmd: python -m stages.evaluate_segmentation
    deps:
      - stages/cpu_pins.py
      - stages/evaluate_segmentation.py
      - pipeline/radarseg/evaluate.py
      - pipeline/radarseg/metrics.py
      - ${data.work_dir}/bev
      - ${data.work_dir}/radar_seg
      - ${data.work_dir}/manifest
    params:
      - data.test
      - segment_radar.threshold
      - evaluate_segmentation
    outs:
      - data/reports/segmentation
      - data/metrics/segmentation.json
      - data/metrics/segmentation_per_sequence.json

  run_odometry:
    # CFEAR-3 on the raw radar: one stage per test sequence computing every odometry.raw_variants (cfear3, imu)
    # in one process (each PNG decoded once per worker); the outs list those variants (a test checks)
    foreach: ${data.test}
    do:
      cmd: python -m stages.run_odometry --sequence ${item} --variants raw
      deps:
        - stages/cpu_pins.py
        - stages/run_odometry.py
        - pipeline/odometry
        - pipeline/io
        - ${data.work_dir}/manifest/${item}/radar.json
        - ${data.raw_dir}/${item}/applanix/imu.csv
        - ${data.raw_dir}/${item}/calib
      params:
        - data.raw_dir
        - data.dataset
        - odometry
      outs:
        - ${odometry.out_dir}/cfear3/${item}.txt
        - ${odometry.out_dir}/cfear3/${item}
        - ${odometry.out_dir}/imu/${item}.txt
        - ${odometry.out_dir}/imu/${item}

  run_odometry_semantic:
    # CFEAR-3 on segment_radar's masked radar: one stage per test sequence computing every
    # odometry.semantic_variants (none_removed, vehicle_removed, only_building, each +imu); separate from
    # run_odometry so that retraining (dvc exp run -S train.lr=...) does not rerun the raw variants
    foreach: ${data.test}
    do:
      cmd: python -m stages.run_odometry --sequence ${item} --variants semantic
      deps:
        - stages/cpu_pins.py
        - stages/run_odometry.py
        - pipeline/odometry
        - pipeline/io
        - ${data.work_dir}/manifest/${item}/radar.json
        - ${data.raw_dir}/${item}/applanix/imu.csv
        - ${data.raw_dir}/${item}/calib
        - ${data.work_dir}/radar_seg/${item}.zarr
      params:
        - data.raw_dir
        - data.work_dir
        - data.dataset
        - odometry
      outs:
        - ${odometry.out_dir}/none_removed/${item}.txt
        - ${odometry.out_dir}/none_removed/${item}
        - ${odometry.out_dir}/vehicle_removed/${item}.txt
        - ${odometry.out_dir}/vehicle_removed/${item}
        - ${odometry.out_dir}/only_building/${item}.txt
        - ${odometry.out_dir}/only_building/${item}
        - ${odometry.out_dir}/none_removed_imu/${item}.txt
        - ${odometry.out_dir}/none_removed_imu/${item}
        - ${odometry.out_dir}/vehicle_removed_imu/${item}.txt
        - ${odometry.out_dir}/vehicle_removed_imu/${item}
        - ${odometry.out_dir}/only_building_imu/${item}.txt
        - ${odometry.out_dir}/only_building_imu/${item}

  evaluate_odometry:
    cmd: python -m stages.evaluate_odometry
    deps:
      - stages/cpu_pins.py
      - stages/evaluate_odometry.py
      - pipeline/metrics
      - pipeline/io
      - ${odometry.out_dir}
      - ${data.work_dir}/manifest
    params:
      - data.raw_dir
      - data.dataset
      - data.test
      - odometry.out_dir
      - evaluate_odometry
    outs:
      - ${evaluate_odometry.metrics_path}
      - ${evaluate_odometry.report_dir}/table2.md
      - ${evaluate_odometry.report_dir}/config.json
    plots:
      - ${evaluate_odometry.report_dir}/trajectories
      - ${evaluate_odometry.report_dir}/fig10_mse.png
      - ${evaluate_odometry.report_dir}/fig10.json:
          x: sequence
          y: trans_improvement_pct

  build_map:
    # OSM buildings -> wall segments (WallMap .npz) per test sequence; localization reads the .npz, not the XML
    foreach: ${data.test}
    do:
      cmd: python -m stages.build_map --sequence ${item}
      deps:
        - stages/cpu_pins.py
        - stages/build_map.py
        - pipeline/localization/map.py
        - pipeline/localization/walls.py
        - ${data.raw_dir}/map.osm   # = build_map.osm of the synthetic world; real data: ${data.raw_dir}/${item}/map.osm
      params:
        - data.raw_dir
        - build_map
      outs:
        - ${build_map.out_dir}/${item}.npz
        - ${build_map.out_dir}/${item}

  localize_osm:
    # radar vs the OSM wall map: one stage per test sequence computing every localization.variants (Table 5
    # rows) in one process; the outs list those variants (a test checks)
    foreach: ${data.test}
    do:
      cmd: python -m stages.localize_osm --sequence ${item}
      deps:
        - stages/cpu_pins.py
        - stages/localize_osm.py
        - pipeline/localization
        - pipeline/config/localization.py   # how each variant's filter settings are resolved (for_variant)
        - pipeline/io
        - ${build_map.out_dir}/${item}.npz
        - ${localization.odometry_dir}   # each variant's odometry <variant>/<seq>.txt (which one is a param)
        - ${data.work_dir}/manifest/${item}/radar.json
        - ${data.raw_dir}/${item}/applanix/radar_poses.csv   # its first row only: the initial pose
        - ${data.work_dir}/radar_seg/${item}.zarr
      params:
        - data.raw_dir
        - data.work_dir
        - data.dataset
        - build_map.out_dir
        - localization
      outs:
        - ${localization.out_dir}/odometry_only/${item}.txt
        - ${localization.out_dir}/odometry_only/${item}.tum
        - ${localization.out_dir}/odometry_only/${item}
        - ${localization.out_dir}/hong/${item}.txt
        - ${localization.out_dir}/hong/${item}.tum
        - ${localization.out_dir}/hong/${item}
        - ${localization.out_dir}/hong_continuity/${item}.txt
        - ${localization.out_dir}/hong_continuity/${item}.tum
        - ${localization.out_dir}/hong_continuity/${item}
        - ${localization.out_dir}/hong_pose_only/${item}.txt
        - ${localization.out_dir}/hong_pose_only/${item}.tum
        - ${localization.out_dir}/hong_pose_only/${item}
        - ${localization.out_dir}/hong_pose_only_continuity/${item}.txt
        - ${localization.out_dir}/hong_pose_only_continuity/${item}.tum
        - ${localization.out_dir}/hong_pose_only_continuity/${item}
        - ${localization.out_dir}/hong_radar_osm/${item}.txt
        - ${localization.out_dir}/hong_radar_osm/${item}.tum
        - ${localization.out_dir}/hong_radar_osm/${item}
        - ${localization.out_dir}/semantic_data/${item}.txt
        - ${localization.out_dir}/semantic_data/${item}.tum
        - ${localization.out_dir}/semantic_data/${item}
        - ${localization.out_dir}/semantic_odometry/${item}.txt
        - ${localization.out_dir}/semantic_odometry/${item}.tum
        - ${localization.out_dir}/semantic_odometry/${item}
        - ${localization.out_dir}/semantic_odometry_pose_only/${item}.txt
        - ${localization.out_dir}/semantic_odometry_pose_only/${item}.tum
        - ${localization.out_dir}/semantic_odometry_pose_only/${item}

  evaluate_localization:
    cmd: python -m stages.evaluate_localization
    deps:
      - stages/cpu_pins.py
      - stages/evaluate_localization.py
      - pipeline/metrics
      - pipeline/io
      - ${localization.out_dir}
      - ${build_map.out_dir}
      - ${data.work_dir}/manifest
    params:
      - data.raw_dir
      - data.dataset
      - data.test
      - localization.out_dir
      - build_map.out_dir
      - localization.variants
      - evaluate_localization
    outs:
      - ${evaluate_localization.metrics_path}   # per-sequence detail; the headline figures are in results/metrics.json
      - ${evaluate_localization.report_dir}/table5.md
      - ${evaluate_localization.report_dir}/config.json
    plots:
      - ${evaluate_localization.report_dir}/trajectories
      - ${evaluate_localization.report_dir}/error_vs_distance:
          x: distance_m
          y: error_m

  report:
    # the last stage: headline metrics (git-tracked, what `dvc exp show` compares) and the paper's tables
    cmd: python -m stages.report
    deps:
      - stages/cpu_pins.py
      - stages/report.py
      - pipeline/report
      - ${evaluate_labels.metrics}
      - data/metrics/segmentation.json
      - ${evaluate_odometry.metrics_path}
      - data/reports/segmentation
      - ${evaluate_odometry.report_dir}/trajectories
      - ${evaluate_localization.metrics_path}
      - ${evaluate_localization.report_dir}/trajectories
    params:
      - data.test
      - data.dataset
      - evaluate_segmentation.weather_sequences
      - evaluate_odometry
      - evaluate_localization
      - report
    metrics:
      - ${report.metrics}:
          cache: false
    outs:
      - ${report.markdown}:
          cache: false
      - ${report.html}

plots:
  - Training loss:
      x: step
      y:
        data/live/train/plots/metrics/train/loss.tsv: loss
  - Validation IoU:
      x: step
      y:
        data/live/train/plots/metrics/val/iou_vehicle.tsv: iou_vehicle
        data/live/train/plots/metrics/val/iou_vegetation.tsv: iou_vegetation
        data/live/train/plots/metrics/val/iou_building.tsv: iou_building
