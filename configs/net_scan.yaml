# Scan preset: the recipe of the shipped railseg/models/scan.onnx (model card scan.json), on
# synthetic train-LiDAR trips with exact truth; checkpoints and early stopping follow the
# validation mast/pole IoU (the landmarks), not the railway mean.
# Data: python train.py prepare --kind scan --out bench/data/net_scan --count 8 --trips 4 \
#         --train-seed 7110 --val-seed 7210 --val-count 3
#       python train.py prepare --kind scan --out bench/data/net_scan_short --count 2.5 \
#         --trips 14 --train-seed 7120 --val-count 0
#       (four 8 s trips, seeds 7110-7113, and fourteen 2.5 s trips, seeds 7120-7133, every
#       fourth with few poles: many places rather than long drives; a 3 s validation trip)
# Run:  python train.py fit --config configs/net_scan.yaml   (60 epochs x 40 crops: 6 min on
#       the 2-core machine at load 1-2)
# Each run writes runs/net_scan/version_N/{config.yaml,metrics.csv,checkpoints/}.
seed_everything: 0
trainer:
  accelerator: cpu
  devices: 1
  deterministic: true
  max_epochs: 60
  max_time: "00:00:20:00"
  log_every_n_steps: 5
  num_sanity_val_steps: 0
  enable_model_summary: false
  logger:
    class_path: lightning.pytorch.loggers.CSVLogger
    init_args:
      save_dir: runs
      name: net_scan
  callbacks:
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        monitor: val/iou_mast
        mode: max
        filename: "best-{epoch:03d}-{val/iou_mast:.3f}"
        auto_insert_metric_name: false
    # the weights of the last epoch (save_last would copy the best one's, not the last's)
    - class_path: lightning.pytorch.callbacks.ModelCheckpoint
      init_args:
        filename: last
        enable_version_counter: false
        save_on_train_epoch_end: true  # also when validation runs rarely or not at all
    - class_path: lightning.pytorch.callbacks.EarlyStopping
      init_args:
        monitor: val/iou_mast
        mode: max
        patience: 100  # the one-cycle rate anneals over all 60 epochs
    - class_path: lightning.pytorch.callbacks.LearningRateMonitor
      init_args:
        logging_interval: step
model:
  preset: scan
  net:
    intensity: median  # intensity / (2 x the scan's median): the same poles at any scale
  lr: 0.01
  weight_decay: 0.0001
  schedule: onecycle
  warmup_pct: 0.1
  # other, rail, contact wire, catenary wire, mast: masts and poles are the landmarks
  class_weights: [1.0, 2.0, 2.0, 2.0, 4.0]
  lovasz_weight: 1.0
data:
  train_truth: [bench/data/net_scan/train, bench/data/net_scan_short/train]
  train_pseudo: []
  val_truth: [bench/data/net_scan/val]
  samples_per_epoch: 40
  batch_size: 1
  scan_stride: 2
  min_confidence: 0.5
  scan_other_weight: 1.0
  seed: 0
  augment:
    crop: range
    crop_min: 40.0
    crop_max: 80.0
    centre_railway: 0.0
    rotate_deg: 10.0
    flip: true
    scale_min: 0.95
    scale_max: 1.05
    jitter: 0.01
    dropout: 0.1
    density_min: 0.5
    intensity_gain: 0.1
    intensity_gamma: 0.5  # contrast between materials differs between sensors
    intensity_drop: 0.1  # some scans carry no intensity
    max_points: 40000
