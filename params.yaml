# radseg parameters: one section per stage, validated by pipeline/config.py (unknown keys are errors).
# Change a value here (or `dvc exp run -S section.key=value`) and `dvc repro` reruns what depends on it.

data:
  raw_dir: data/raw          # one Boreas-layout folder per sequence
  work_dir: data/work        # per-sequence zarr stores written by the stages
  dataset: boreas            # boreas | oxford
  sequences: []              # every sequence the pipeline runs on
  train: []                  # training split (subset of sequences)
  test: []                   # test split (subset of sequences)

render_bev:
  range_pool: 4              # raw range bins pooled (max) into one BEV bin
  min_range_m: 2.5           # no supervision nearer than this (m)
  max_range_m: 80.0          # LiDAR supervision range (m): bins beyond are unsupervised
  max_gap_ms: 100.0          # an azimuth is supervised only with a LiDAR scan within this time (ms)
  time_quantum_us: 1000      # point/azimuth times rounded to this before pose interpolation (us)

train:
  seed: 0                    # seeds the initial weights and the window sampling
  lr: 1.0e-4                 # AdamW learning rate (paper)
  weight_decay: 1.0e-6       # AdamW weight decay (paper)
  beta1: 0.9                 # AdamW beta1 (paper)
  beta2: 0.999               # AdamW beta2
  width: 8                   # channels of the first U-Net level, doubling per level
  depth: 3                   # U-Net levels (azimuths and windows must be multiples of 2**depth)
  epochs: 12                 # epochs (a checkpoint after each; a rerun resumes from the last)
  steps_per_epoch: 60        # optimiser steps per epoch
  batch_size: 8              # range windows per step, summed over all processes
  window_bins: 64            # training window along range, in pooled bins, inside LiDAR range
  focal_alpha: 0.25          # focal loss weight of positives (negative disables)
  focal_gamma: 2.0           # focal loss exponent
  val_fraction: 0.15         # last fraction of each training sequence used for validation
  val_scans: 8               # validation scans per epoch (evenly spaced)
  threads: 0                 # torch threads per process; 0 = cores / processes

segment_radar:
  window_bins: 256           # sliding window along range (pooled bins), over the whole range
  overlap: 0.25              # fraction of each window shared with the next (blended)
  batch: 8                   # windows per forward pass
  threshold: 0.5             # class probability above which a bin counts as that class
  variants:                  # masked radar image -> classes whose bins are kept (others zeroed)
    none_removed: [vehicle, vegetation, building]
    vehicle_removed: [vegetation, building]
    only_building: [building]

evaluate_segmentation:
  weather_sequences: []      # test sequences recorded in rain/snow, reported separately
  overlay_scans: 3           # overlay PNGs (radar, prediction, labels) per test sequence
