# radseg pipeline. Each stage is one `radseg <stage>` CLI; `dvc repro` runs what changed.
stages:
  simulate:
    cmd: python -m stages.simulate --params params.yaml --out data/raw
    deps:
      - pipeline/sim
      - pipeline/io
      - stages/simulate.py
    params:
      - simulate
      - data.sequences
    outs:
      - data/raw
