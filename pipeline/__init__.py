"""radseg library: pure functions and small classes, arrays in and arrays out.

Nothing in this package reads ``params.yaml`` or the command line; the CLIs in
``stages/`` do that and pass typed configs (``pipeline.config``) in.
"""
