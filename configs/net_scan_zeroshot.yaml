# Scan preset, zero-shot recipe (issue 25): the levelled frame (heights above the track bed
# ahead, railseg.net.inputs.model_frame), randomised trips (every sensor preset, mounting
# height and pitch, intensity convention, mast design and look-alike drawn per trip) beside
# the default trips of configs/net_scan.yaml, and the train-LiDAR augmentations (forward
# windows, raw echo strength falling with range).
# Data: python train.py prepare --kind scan --out bench/data/net_scan_z --count 3 --trips 20 \
#         --train-seed 9100 --val-seed 9200 --val-count 3 --randomise
#       and the two sets of configs/net_scan.yaml (bench/data/net_scan, net_scan_short)
# Run:  python train.py fit --config configs/net_scan_zeroshot.yaml
seed_everything: 0
trainer:
  accelerator: cpu
  devices: 1
  deterministic: true
  max_epochs: 40
  check_val_every_n_epoch: 4  # two validation trips of whole scans: every epoch doubles the time
  max_time: "00:00:30:00"
  log_every_n_steps: 5
  num_sanity_val_steps: 0
  enable_model_summary: false
  logger:
    class_path: lightning.pytorch.loggers.CSVLogger
    init_args:
      save_dir: runs
      name: net_scan_zeroshot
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
        patience: 100  # the one-cycle rate anneals over all 40 epochs
    - class_path: lightning.pytorch.callbacks.LearningRateMonitor
      init_args:
        logging_interval: step
model:
  preset: scan
  net:
    intensity: median  # intensity / (2 x the scan's median): the same poles at any scale
    frame: level  # heights above the track bed ahead: any mounting height and pitch alike
  lr: 0.01
  weight_decay: 0.0001
  schedule: onecycle
  warmup_pct: 0.1
  # other, rail, contact wire, catenary wire, mast: masts and poles are the landmarks
  class_weights: [1.0, 2.0, 2.0, 2.0, 4.0]
  lovasz_weight: 1.0
data:
  train_truth:
    - bench/data/net_scan_z/train
    - bench/data/net_scan/train
    - bench/data/net_scan_short/train
  train_pseudo: []
  val_truth: [bench/data/net_scan_z/val, bench/data/net_scan/val]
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
    intensity_gamma: 0.7  # contrast between materials differs between sensors
    intensity_drop: 0.15  # some scans carry no intensity
    class_intensity: 0.3  # each material brighter or darker with the wavelength
    intensity_range: 1.5  # raw echo strength falls with range on some units
    window: 0.3  # forward-facing units and spinning ones whose rear the train hides
    max_points: 40000
