# Run J (2026-12-24; tried, not shipped: docs/network.md, "Masts of any brightness"): the
# shipped model (run I) fine-tuned for masts of any design and brightness, on top of
# configs/net_als.yaml, configs/net_als_finetune.yaml and configs/net_als_anysurvey.yaml:
#   python train.py fit --config configs/net_als.yaml --config configs/net_als_finetune.yaml \
#     --config configs/net_als_anysurvey.yaml --config configs/net_als_masts.yaml \
#     --trainer.logger.init_args.name runJ
# With run I, masts darker than their tile's median are lost (every mast of development
# families columns and helicopter set to half the median: mast IoU 0.951 -> 0.217;
# bench.experiments.mast_brightness): the generator's masts are never dark. Each crop here
# scales the masts' intensity by one factor in exp(+-0.7), and a tenth folder has each mast's
# design drawn from H-beam, lattice and round concrete:
#   python -m synthetic als bench/data/gen/s7110m --tiles 16 --seed 7110 --size 100 \
#     --mast-designs h_beam,lattice,concrete
# Run J2: the same without s7110m (--data.train_truth of the nine folders above it) and with
# --model.lr 0.001 --trainer.logger.init_args.name runJ2.
model:
  init_from: railseg/models/als.onnx
data:
  train_truth: [bench/data/gen/s7100, bench/data/gen/s7101, bench/data/gen/s7102,
                bench/data/gen/s7103r, bench/data/gen/s7104i, bench/data/gen/s7105r,
                bench/data/gen/s7107_d10, bench/data/gen/s7108t15, bench/data/gen/s7109r,
                bench/data/gen/s7110m]
  augment:
    intensity_noise: 0.1  # as run I
    class_intensity: 0.7
    class_intensity_classes: [4]  # mast (railseg.classes training index)
