"""Synthetic railway corridors with exact truth: ALS tiles, train-LiDAR scans, networks, trips.

Main entry points: :func:`synthetic.tiles.generate_tiles` (labelled ALS tiles),
:func:`synthetic.trip.generate_trip` (train-LiDAR trips),
:func:`synthetic.scene.build_scene` (the scene model shared with the train-LiDAR ray caster)
and ``python -m synthetic {als,trip,preview}`` (:mod:`synthetic.cli`). See
``synthetic/README.md``.
"""
