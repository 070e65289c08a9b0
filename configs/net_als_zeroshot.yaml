# EXPERIMENT, not the shipped model: the widened recipe for surveys this generator does not
# make (docs/network.md, "Zero-shot: what has been tried"). Half the tiles are --randomise
# draws (materials' reflectance, return numbering, system heights 0.3-2 m, trolley wires,
# every survey family) and the crops change each class's intensity and the survey's return
# numbering (augment: class_intensity, returns_single, returns_drop).
# Two runs (2026-12-24, 2-core CPU), scored on the development families of bench.generalization
# (bench/results/eval_z_dev.md, eval_f_dev.md):
#   z: from scratch, this file as it is (100 epochs, 17.6 min):
#        python train.py fit --config configs/net_als_zeroshot.yaml
#   f: the shipped als.onnx fine-tuned with it (100 epochs, BatchNorms frozen, 12 min):
#        python train.py fit --config configs/net_als_zeroshot.yaml \
#          --config configs/net_als_finetune.yaml --trainer.max_epochs 100
#   Both are far below the shipped model on the in-house families (helicopter railway mIoU
#   0.797 and 0.896 against 0.947) and above it only on the randomised one (0.675 and 0.706
#   against 0.394): neither was shipped.
# Data: python -m synthetic als bench/data/gen/s7100 --tiles 16 --seed 7100 --size 100
#       python -m synthetic als bench/data/gen/s7101 --tiles 16 --seed 7101 --size 100
#       python -m synthetic als bench/data/gen/s7103r --tiles 16 --seed 7103 --size 100 --randomise
#       python -m synthetic als bench/data/gen/s7105r --tiles 16 --seed 7105 --size 100 --randomise
#       python -m synthetic als bench/data/gen/s7106r --tiles 16 --seed 7106 --size 100 --randomise
#       python -m synthetic als bench/data/gen/s7104i --tiles 16 --seed 7104 --size 100 --ideal
#       python -m synthetic als bench/data/gen/val7200 --tiles 3 --seed 7200 --size 100
#       python -m synthetic als bench/data/gen/val7201r --tiles 3 --seed 7201 --size 100 --randomise
seed_everything: 0
trainer:
  accelerator: cpu
  devices: 1
  deterministic: true
  max_epochs: 100
  max_time: "00:00:24:00"
  log_every_n_steps: 5
  check_val_every_n_epoch: 5  # 6 validation tiles of 100 m take as long as an epoch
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
  train_truth: [bench/data/gen/s7100, bench/data/gen/s7101, bench/data/gen/s7103r,
                bench/data/gen/s7105r, bench/data/gen/s7106r, bench/data/gen/s7104i]
  train_pseudo: []
  val_truth: [bench/data/gen/val7200, bench/data/gen/val7201r]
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
    class_intensity: 0.7  # rails brighter or darker than ballast, per sensor and polish
    returns_single: 0.3  # surveys that number no returns (every point 1 of 1)
    returns_drop: 0.2  # formats without return numbers
    max_points: 40000  # a 40 m crop at 25 pts/m2: full density (rails need it)
