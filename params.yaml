# radseg parameters: one section per stage, validated by pipeline/config.py (unknown keys are errors).
# Change a value here (or `dvc exp run -S section.key=value`) and `dvc repro` reruns what depends on it.

data:
  raw_dir: data/raw          # one Boreas-layout folder per sequence
  work_dir: data/work        # per-sequence zarr stores written by the stages
  dataset: boreas            # boreas | oxford
  sequences: []              # every sequence the pipeline runs on
  train: []                  # training split (subset of sequences)
  test: []                   # test split (subset of sequences)
