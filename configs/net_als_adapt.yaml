# Adapting the shipped ALS network to your own survey, with every knob at hand (railseg adapt
# does the same in one command, with self-training rounds on top: docs/network.md, "Adapting
# to a survey"). Name your folder of unlabelled LAS/LAZ tiles:
#   python train.py fit --config configs/net_als_adapt.yaml --data.train_pseudo '[my/tiles]'
# The classical teacher labels the tiles once (points below data.min_confidence are left
# out); the shipped synthetic anchor set (railseg/models/als_anchor.npz) is mixed in; the
# weights start from railseg/models/als.onnx with every BatchNorm frozen. No validation data
# is needed: the last checkpoint is kept (runs/net_als_adapt/version_N/checkpoints/last.ckpt),
# then: python -m railseg export runs/net_als_adapt/version_N/checkpoints/last.ckpt my.onnx
seed_everything: 0
trainer:
  accelerator: cpu
  devices: 1
  deterministic: true
  max_epochs: 60
  max_time: "00:00:15:00"
  log_every_n_steps: 5
  num_sanity_val_steps: 0
  enable_model_summary: false
  logger:
    class_path: lightning.pytorch.loggers.CSVLogger
    init_args:
      save_dir: runs
      name: net_als_adapt
  callbacks:
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        filename: last
        enable_version_counter: false
        save_on_train_epoch_end: true
model:
  preset: als
  init_from: railseg/models/als.onnx
  freeze_norm: true
  lr: 0.002
  weight_decay: 0.0001
  schedule: onecycle
  warmup_pct: 0.1
  class_weights: [1.0, 2.0, 4.0, 4.0, 2.0]
  lovasz_weight: 1.0
data:
  train_truth: []
  train_pseudo: []
  val_truth: []
  anchor: railseg/models/als_anchor.npz
  samples_per_epoch: 32
  batch_size: 1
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
    max_points: 40000
