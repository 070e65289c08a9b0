# The shipped railseg/models/als.onnx (2026-12-24): the model before it, fine-tuned twice so that
# it reads no return numbers (NetConfig.returns = ignore), on top of configs/net_als.yaml and
# configs/net_als_finetune.yaml (docs/network.md, "Zero-shot"). The model before read
# number_of_returns > 1 as "wire": on files that number every point 1 of 1 it lost every wire.
# The model card (railseg/models/als.json) has the exact commands, data and figures.
#   step 1 (200 epochs, 13 min): the previous als.onnx (git show a140d65:railseg/models/als.onnx
#     > prev.onnx), mast class weight 2 and the first seven folders below:
#       python train.py fit --config configs/net_als.yaml --config configs/net_als_finetune.yaml \
#         --config configs/net_als_anysurvey.yaml --model.init_from prev.onnx \
#         --model.class_weights "[1.0, 2.0, 4.0, 4.0, 2.0]" \
#         --data.train_truth "[<the first seven folders>]"
#   step 2 (200 epochs, 14 min): step 1's last.ckpt, this file as it is:
#       python train.py fit --config configs/net_als.yaml --config configs/net_als_finetune.yaml \
#         --config configs/net_als_anysurvey.yaml --model.init_from <step 1>/checkpoints/last.ckpt
#   then: python -m railseg export <step 2>/checkpoints/last.ckpt railseg/models/als.onnx
# Data (16 tiles of 100 m each; validation 3 each):
#   python -m synthetic als bench/data/gen/s7100 --tiles 16 --seed 7100 --size 100
#   python -m synthetic als bench/data/gen/s7101 --tiles 16 --seed 7101 --size 100
#   python -m synthetic als bench/data/gen/s7102 --tiles 16 --seed 7102 --size 100
#   python -m synthetic als bench/data/gen/s7103r --tiles 16 --seed 7103 --size 100 --randomise
#   python -m synthetic als bench/data/gen/s7104i --tiles 16 --seed 7104 --size 100 --ideal
#   python -m synthetic als bench/data/gen/s7105r --tiles 16 --seed 7105 --size 100 --randomise
#   python -m synthetic als bench/data/gen/s7107_d10 --tiles 16 --seed 7107 --size 100 \
#     --density 10 --tracks 2
#   python -m synthetic als bench/data/gen/s7108t15 --tiles 16 --seed 7108 --size 100 --look-tilt 15
#   python -m synthetic als bench/data/gen/s7109r --tiles 16 --seed 7109 --size 100 --randomise
#   python -m synthetic als bench/data/gen/val7200 --tiles 3 --seed 7200 --size 100
#   python -m synthetic als bench/data/gen/val7201r --tiles 3 --seed 7201 --size 100 --randomise
# s7103r, s7105r and val7201r were drawn before --randomise drew the look tilt (commit 2b4853f):
# drawn today they hold other tiles; `git checkout d375f02` draws the ones trained on.
trainer:
  max_epochs: 200
  max_time: "00:00:30:00"
  check_val_every_n_epoch: 5  # 6 validation tiles, one of 1.4 M points
model:
  net:
    returns: ignore
  # other, rail, contact wire, catenary wire, mast
  class_weights: [1.0, 2.0, 4.0, 4.0, 3.0]
data:
  train_truth: [bench/data/gen/s7100, bench/data/gen/s7101, bench/data/gen/s7102,
                bench/data/gen/s7103r, bench/data/gen/s7104i, bench/data/gen/s7105r,
                bench/data/gen/s7107_d10, bench/data/gen/s7108t15, bench/data/gen/s7109r]
  val_truth: [bench/data/gen/val7200, bench/data/gen/val7201r]
