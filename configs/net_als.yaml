# ALS preset: the training settings of both runs behind the shipped railseg/models/als.onnx
# (130 epochs x 32 crops, one-cycle lr 0.01 from scratch; fine-tuning adds
# configs/net_als_finetune.yaml), with this config's own data folders (64 tiles of 100 m in the
# four folders under data, made by the Data commands below).
# It is NOT the record of those runs. The model card (railseg/models/als.json, "commands") has
# their exact commands: the training bench (python -m bench.experiments.training --data
# bench/data/exp16 --minutes 19.5 --threads 2) with other folders, bench/data/exp16/train,
# bench/data/exp32_b, bench/data/more/s7102 and bench/data/more/s7103r (and bench/data/more/s7104i
# for fine-tuning), validated on bench/data/exp16/val. Those folders came from the same seeds and
# generator commands as the ones below (7100, 7101, 7102, 7103 --randomise; 7104 --ideal), drawn
# by the generator of that time: a folder drawn today holds other tiles. The two steps:
#   1. from scratch. That run listed its four folders, but the data module of the time read
#      only the first 32 tiles (seeds 7100 and 7101; fixed since), so to repeat it here list
#      only the first two folders:
#        python train.py fit --config configs/net_als.yaml \
#          --data.train_truth "[bench/data/net_als/train, bench/data/net_als_b/train]"
#      (bench/results/exp_i_intensity.md has its learning curve). With all 64 tiles, as
#      written here, it is a run the shipped model was not made from.
#   2. fine-tuning of the exported step-1 model on 80 tiles (the four folders below plus 16
#      tiles of seed 7104 --ideal), with every BatchNorm frozen:
#        python -m synthetic als bench/data/net_als_e/train --tiles 16 --seed 7104 --size 100 \
#          --ideal
#        python train.py fit --config configs/net_als.yaml --config configs/net_als_finetune.yaml \
#          --data.train_truth "[bench/data/net_als/train, bench/data/net_als_b/train, \
#            bench/data/net_als_c/train, bench/data/net_als_d/train, bench/data/net_als_e/train]"
#      (net_als_finetune.yaml starts from railseg/models/als.onnx: point model.init_from at
#      the step-1 export to repeat the chain; bench/results/exp_m_finetune.md has the run).
# Data: python train.py prepare --out bench/data/net_als   (16 train tiles of 100 m, seed 7100;
#         3 val tiles, seed 7200)
#       python train.py prepare --out bench/data/net_als_b --train-seed 7101 --val-count 0
#       python train.py prepare --out bench/data/net_als_c --train-seed 7102 --val-count 0
#       python -m synthetic als bench/data/net_als_d/train --tiles 16 --seed 7103 --size 100 \
#         --randomise   (every survey, sensor and error parameter drawn)
# Run:  python train.py fit --config configs/net_als.yaml   (capped at 20 min; on a slower
#       machine lower max_epochs: a one-cycle run cut before it anneals scores lower)
# Each run writes runs/net_als/version_N/{config.yaml,metrics.csv,checkpoints/}.
seed_everything: 0
trainer:
  accelerator: cpu
  devices: 1
  deterministic: true
  max_epochs: 130
  max_time: "00:00:20:00"
  log_every_n_steps: 5
  num_sanity_val_steps: 0
  enable_model_summary: false
  logger:
    class_path: lightning.pytorch.loggers.CSVLogger
    init_args:
      save_dir: runs
      name: net_als
  callbacks:
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        monitor: val/miou
        mode: max
        filename: "best-{epoch:03d}-{val/miou:.3f}"
        auto_insert_metric_name: false
    # the weights of the last epoch (save_last would copy the best one's, not the last's)
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        filename: last
        enable_version_counter: false
        save_on_train_epoch_end: true  # also when validation runs rarely or not at all
    - class_path: lightning.pytorch.callbacks.EarlyStopping
      init_args:
        monitor: val/miou
        mode: max
        patience: 100
    - class_path: lightning.pytorch.callbacks.LearningRateMonitor
      init_args:
        logging_interval: step
model:
  preset: als
  lr: 0.01
  weight_decay: 0.0001
  schedule: onecycle
  warmup_pct: 0.1
  # other, rail, contact wire, catenary wire, mast: wires are a fraction of a percent of a tile
  class_weights: [1.0, 2.0, 4.0, 4.0, 2.0]
  lovasz_weight: 1.0
data:
  train_truth: [bench/data/net_als/train, bench/data/net_als_b/train, bench/data/net_als_c/train,
                bench/data/net_als_d/train]
  train_pseudo: []
  val_truth: [bench/data/net_als/val]
  samples_per_epoch: 32
  batch_size: 1
  val_window_m: 50.0
  min_confidence: 0.5
  seed: 0
  augment:
    crop: square
    crop_min: 25.0
    crop_max: 40.0
    centre_railway: 0.7
    rotate_deg: 180.0
    flip: true
    scale_min: 0.95
    scale_max: 1.05
    jitter: 0.01
    dropout: 0.1
    density_min: 0.5
    intensity_gain: 0.1
    intensity_gamma: 0.5  # contrast between materials differs between sensors
    intensity_drop: 0.1  # some files carry no intensity
    max_points: 40000  # a 40 m crop at 25 pts/m2: full density (rails need it)
