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
