"""The segmentation network: inputs, voxel tables, model, ONNX export and runtime.

Modules are imported directly (``railseg.net.model``, ``railseg.net.runtime``); this package
imports nothing, so the light parts stay light.
"""
