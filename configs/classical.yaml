# Classical segmenter settings: python infer.py IN OUT --method classical --config configs/classical.yaml
# Every key is optional (defaults in railseg/classical/config.py); `railseg dump-config` lists all.
io:
  write_probabilities: true
classical:
  variant: robust        # robust | seed (seed 000, as published)
  seed: 0                # RANSAC seed (seed variant)
  rails:
    gauge: 1.435         # m between inner head faces; every stage and both variants use it
    search_tol: 0.12     # m, lateral tolerance of each rail around the gauge-paired model
    min_length: 20.0     # m, shortest track kept
