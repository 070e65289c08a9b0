"""Synthetic railway corridors with exact truth: ALS tiles, train-LiDAR scans, networks, trips.

Main entry points: :func:`synthetic.als.generate_tiles` (labelled ALS tiles),
:func:`synthetic.scene.build_scene` (the scene model shared with the train-LiDAR ray caster)
and ``python -m synthetic {als,preview,trip}``. See ``synthetic/README.md``.
"""
