# Fine-tuning the shipped ALS model, applied on top of net_als.yaml:
#   python train.py fit --config configs/net_als.yaml --config configs/net_als_finetune.yaml
# The weights start from the exported railseg/models/als.onnx (railseg.net.unfold recovers
# them); BatchNorms stay in eval mode (freeze_norm), so one crop per batch adds no
# batch-statistic noise; a lower one-cycle peak rate than training from scratch.
model:
  init_from: railseg/models/als.onnx
  freeze_norm: true
  lr: 0.002
