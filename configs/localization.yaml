# Train localization settings (defaults in railseg/localization/config.py); every key optional.
railmap:
  railway: [rail]        # railway=* ways read; add tram, light_rail, subway for city networks
  exclude_service: []    # service=* values left out, e.g. [yard, spur]
  epsg: null             # EPSG code of the local frame when a trip has no frame.json
  densify_m: 1.0         # m, longest polyline segment of an edge
  max_turn_deg: 30.0     # largest heading change of a move at a node (switch legs never join)
  tangent_m: 4.0         # m, length over which an edge's end heading is measured
  branch: uniform        # successor at a switch: uniform | straight
  near_m: 50.0           # m, a first fix farther than this from every rail is an error
landmark_map:
  cluster_m: 0.8         # m, pole detections closer than this are one pole
  min_hits: 3            # detections a mapped pole needs
  max_range_m: 40.0      # m, detections farther from the sensor are not used
  compare_m: 1.5         # m, radius matching map poles to truth
groundtruth:
  lookahead_m: 7.0       # m, distance to the look-ahead fix (seed IV-A)
  max_std_m: 10.0        # m, fixes reporting a larger std_m are dropped
  max_offset_m: 15.0     # m, fixes farther than this from the matched path are dropped
  max_path_factor: 3.0   # longest path searched: this times the straight distance + 100 m
