# The limits profile of `railseg ohl` (the defaults of railseg/ohl/config.py, written out).
# Copy it, change the values for your line and pass it with `railseg ohl TILES OUT --profile FILE`.
# A profile holds the keys below; a key left out keeps its default.
#
# Sources (AC main lines, standard gauge, 1600 mm pantograph; docs/ohl.md, "Limits"):
#  - TSI Energy, Commission Regulation (EU) No 1301/2014, 4.2.9.1: nominal contact wire height
#    5.00-5.75 m; greatest design height 6.20 m below 250 km/h (5.30 m above); 6.50 m with
#    tolerances and uplift. It leaves the lowest height to EN 50119 (clause 5.10.4).
#  - German EBO / EBOA: lowest contact wire height 4.95 m at 15 kV (5.02 m at 25 kV).
#  - TSI Energy 4.2.9.2: 0.40 m greatest lateral deviation of the contact wire for the
#    1600 mm pantograph (a limit under crosswind: a static check against it is lenient;
#    lines above 200 km/h often keep 0.30 m).
#  - Usual national design heights: DB 5.50 m (Re 200) and 5.75 m (Re 75-160); ProRail 5.50 m;
#    Bane NOR 5.60 m; Network Rail (25 kV) 4.70 m nominal with 4.14 m least: set
#    design_height_m and min_height_m for such a line.
#  - Height tolerance: rulebooks keep +-30 mm at installation (Bane NOR); 0.10 m is chosen
#    here because an ALS survey measures the height to about 2-4 cm and a lone metre is noise.
#  - Mast lean 1.0 deg and span length 80 m are investigation thresholds (DB standard designs
#    span up to 80 m; masts are raked by design, installation tolerance about 2 mm/m).
#  - Clearance: vegetation is kept 2.5 m from live parts (DB; 3.0 m Bane NOR); EN 50119 static
#    air clearance at 25 kV is 270 mm (150 mm at 15 kV).
contact_wire:
  min_height_m: 4.95
  max_height_m: 6.2
  design_height_m: null  # null: each track's median measured height
  height_tolerance_m: 0.1
  max_stagger_m: 0.4
  min_run_m: 3.0
mast:
  max_lean_deg: 1.0
span:
  max_length_m: 80.0
clearance:
  envelope_m: 2.5
  min_distance_m: 0.27
  min_points: 5
  support_zone_m: 2.5
  vehicle_gauge_half_width_m: 1.8
measure:
  window_m: 4.0
  min_points: 3
  max_lateral_m: 1.2
  contact_band_m: [3.5, 8.0]
  mast_reach_m: [1.5, 5.0]
  leg_band_m: [-3.0, 4.5]
