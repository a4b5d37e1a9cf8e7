# radseg pipeline. Each stage is one `radseg <stage>` CLI; `dvc repro` runs what changed.
stages:
  segment_ground:
    foreach: ${data.sequences}
    do:
      cmd: python -m stages.segment_ground --sequence ${item}
      deps:
        - stages/segment_ground.py
        - pipeline/lidar/ground.py
        - pipeline/lidar/fov.py
        - ${data.raw_dir}/${item}/lidar
        - ${data.raw_dir}/${item}/calib
      params:
        - data.raw_dir
        - data.work_dir
        - data.dataset
        - segment_ground
      outs:
        - ${data.work_dir}/${item}/ground.zarr

  label_lidar:
    foreach: ${data.sequences}
    do:
      cmd: python -m stages.label_lidar --sequence ${item}
      deps:
        - stages/label_lidar.py
        - pipeline/lidar/segmenters
        - pipeline/lidar/shape.py
        - pipeline/lidar/taxonomy.py
        - pipeline/io/semantickitti.py
        - ${data.raw_dir}/${item}
        - ${data.work_dir}/${item}/ground.zarr
      params:
        - data.raw_dir
        - data.work_dir
        - data.dataset
        - label_lidar
      outs:
        - ${data.work_dir}/${item}/labels_raw.zarr

  refine_labels:
    foreach: ${data.sequences}
    do:
      cmd: python -m stages.refine_labels --sequence ${item}
      deps:
        - stages/refine_labels.py
        - pipeline/lidar/refine.py
        - ${data.raw_dir}/${item}/lidar
        - ${data.work_dir}/${item}/ground.zarr
        - ${data.work_dir}/${item}/labels_raw.zarr
      params:
        - data.raw_dir
        - data.work_dir
        - data.dataset
        - refine_labels
      outs:
        - ${data.work_dir}/${item}/labels.zarr

  evaluate_labels:
    cmd: python -m stages.evaluate_labels
    deps:
      - stages/evaluate_labels.py
      - pipeline/lidar/metrics.py
      - pipeline/lidar/bev.py
      - pipeline/lidar/segmenters
      - pipeline/lidar/refine.py
      - ${data.raw_dir}
      - ${data.work_dir}
    params:
      - data
      - label_lidar
      - refine_labels
      - evaluate_labels
    outs:
      - ${evaluate_labels.reports_dir}
    metrics:
      - ${evaluate_labels.metrics}:
          cache: false

  run_odometry:
    # CFEAR-3 on the raw radar: one stage per test sequence x raw variant (cfear3, imu)
    matrix:
      seq: ${data.test}
      variant: ${odometry.raw_variants}
    cmd: python -m stages.run_odometry --sequence ${item.seq} --variant ${item.variant}
    deps:
      - stages/run_odometry.py
      - pipeline/odometry
      - pipeline/io
      - ${data.raw_dir}/${item.seq}/radar
      - ${data.raw_dir}/${item.seq}/applanix/imu.csv
      - ${data.raw_dir}/${item.seq}/calib
    params:
      - data.raw_dir
      - data.dataset
      - odometry
    outs:
      - ${odometry.out_dir}/${item.variant}/${item.seq}.txt
      - ${odometry.out_dir}/${item.variant}/${item.seq}

  run_odometry_semantic:
    # CFEAR-3 on segment_radar's masked radar (none_removed, vehicle_removed, only_building, each +imu)
    matrix:
      seq: ${data.test}
      variant: ${odometry.semantic_variants}
    cmd: python -m stages.run_odometry --sequence ${item.seq} --variant ${item.variant}
    deps:
      - stages/run_odometry.py
      - pipeline/odometry
      - pipeline/io
      - ${data.raw_dir}/${item.seq}/radar
      - ${data.raw_dir}/${item.seq}/applanix/imu.csv
      - ${data.raw_dir}/${item.seq}/calib
      - ${data.work_dir}/${item.seq}/radar_seg.zarr
    params:
      - data.raw_dir
      - data.work_dir
      - data.dataset
      - odometry
    outs:
      - ${odometry.out_dir}/${item.variant}/${item.seq}.txt
      - ${odometry.out_dir}/${item.variant}/${item.seq}

  evaluate_odometry:
    cmd: python -m stages.evaluate_odometry
    deps:
      - stages/evaluate_odometry.py
      - pipeline/metrics
      - pipeline/io
      - ${odometry.out_dir}
      - ${data.raw_dir}
    params:
      - data.raw_dir
      - data.dataset
      - data.test
      - odometry.out_dir
      - evaluate_odometry
    metrics:
      - ${evaluate_odometry.metrics_path}:
          cache: false
    outs:
      - ${evaluate_odometry.report_dir}/table2.md:
          cache: false
      - ${evaluate_odometry.report_dir}/config.json:
          cache: false
    plots:
      - ${evaluate_odometry.report_dir}/trajectories:
          cache: false
      - ${evaluate_odometry.report_dir}/fig10_mse.png:
          cache: false
      - ${evaluate_odometry.report_dir}/fig10.json:
          x: sequence
          y: trans_improvement_pct
          cache: false
