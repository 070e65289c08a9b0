"""Benchmarks, evaluations and fitters of railseg, run from the repository root as modules.

Each prints figures measured side by side in one run and writes them to ``bench/results/``
(tests assert behaviour, never wall-clock time). Generated tiles and trips are cached under
``bench/data/`` (git-ignored). ``python -m bench.GROUP.NAME --help`` lists each one's options.

- :mod:`bench.speed`: ``las_io`` (railseg I/O against laspy), ``classical`` (the classical
  pipeline end to end), ``net`` (the network, onnxruntime against torch, memory), ``memory``
  (peak memory per stage, by points and by area), ``generators`` (the synthetic generators),
  ``scale`` (survey scale: workers, Dask, buffer, resume, catalogue, edges).
- :mod:`bench.quality`: ``classical`` (IoU of the classical segmenter on held-out tiles),
  ``net`` (trained ALS models beside the teacher), ``net_intensity`` (ALS models at other
  intensity scales), ``scan_poles`` (poles in train-LiDAR scans), ``localization`` (replays
  of held-out trips in the layout of the seed's Table I).
- :mod:`bench.experiments`: ``training`` (a training run, its learning curve and held-out
  IoU), ``rail_band`` (a check of widening the network's rails), ``localization_dev``
  (re-runs of the filter on recorded sensing).
- :mod:`bench.fit_pole_verify`: fits the shipped pole verifier,
  ``railseg/models/pole_verify.json``.
"""
