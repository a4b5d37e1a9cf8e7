# radseg pipeline. Each stage is one `radseg <stage>` CLI; `dvc repro` runs what changed.
stages: {}
