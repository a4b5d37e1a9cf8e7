# radseg pipeline. Each stage is one `radseg <stage>` CLI; `dvc repro` runs what changed.
stages:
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
