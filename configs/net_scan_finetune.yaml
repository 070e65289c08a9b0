# Fine-tuning the shipped scan model on drawn sensors (issue 25), applied on top of
# net_scan.yaml:
#   python train.py fit --config configs/net_scan.yaml --config configs/net_scan_finetune.yaml
# The weights start from the exported railseg/models/scan.onnx (railseg.net.unfold recovers
# them), BatchNorms stay in eval mode (freeze_norm), at a fifth of the peak rate. The crops
# come from randomised trips (every sensor preset, mounting height and pitch, intensity
# convention, mast design and look-alike drawn per trip) beside the default trips, with the
# train-LiDAR augmentations of configs/net_scan_zeroshot.yaml; the input frame stays the
# sensor's (the shipped model's). Data: the two sets of net_scan.yaml and
#   python train.py prepare --kind scan --out bench/data/net_scan_z --count 3 --trips 20 \
#     --train-seed 9100 --val-seed 9200 --val-count 3 --randomise
trainer:
  max_epochs: 20
  check_val_every_n_epoch: 4
  logger:
    class_path: lightning.pytorch.loggers.CSVLogger
    init_args:
      save_dir: runs
      name: net_scan_finetune
model:
  init_from: railseg/models/scan.onnx
  freeze_norm: true
  lr: 0.002
data:
  train_truth:
    - bench/data/net_scan_z/train
    - bench/data/net_scan/train
    - bench/data/net_scan_short/train
  val_truth: [bench/data/net_scan_z/val, bench/data/net_scan/val]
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
    intensity_gamma: 0.7
    intensity_drop: 0.15
    class_intensity: 0.3
    intensity_range: 1.5
    window: 0.3
    max_points: 40000
