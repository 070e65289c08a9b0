# Train localization settings (defaults in railseg/localization/config.py); every key optional.
# Use: railseg replay TRIP --out RESULT -c configs/localization.yaml
localization:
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
    deskew: true           # move each detection to the sweep end with the scan's motion
    sweep_start_deg: null  # azimuth of a sweep's first column (deg, +y left), clockwise;
    sweep_deg: null        #   azimuth swept per period; null: the trip's trip.json lidar, else 180 / 360
  groundtruth:
    lookahead_m: 7.0       # m, distance to the look-ahead fix (seed IV-A)
    max_std_m: 10.0        # m, fixes reporting a larger std_m are dropped
    max_offset_m: 15.0     # m, fixes farther than this from the matched path are dropped
    target_slack_m: 1.5    # m, look-ahead targets: edges this much farther than the nearest
    rewind_offset_m: 3.0   # m, rms offset of the fixes a rewound path must keep
    rewind_fixes: 30       # anchors the matching may rewind when a fix is unreachable
    max_path_factor: 3.0   # longest path searched: this times the straight distance + 100 m
  landmarks:
    min_points: 8            # fewest points of a pole instance
    min_height_m: 2.0        # smallest height extent of a pole (m)
    max_diameter_m: 1.2      # largest horizontal extent (m)
    min_verticality: 0.85    # |z| of the instance's main axis, at least
    max_range_m: 60.0        # farther instances are dropped (m)
    min_range_m: 2.5         # nearer points are not searched (m, horizontal; the own train)
    sigma0_m: 0.15           # foot point std at zero range (m)
    sigma_per_m: 0.006       # std growth per metre of range
    cluster_cell_m: 0.4      # column grid of NetPoles clustering
    trunk_radius_m: 0.5      # NetPoles: keep the points this near (xy) the lower half's mean
    net_every_scans: 2       # NetPoles segments every n-th scan (5 Hz at 10 Hz scans)
    beside_odometry: true    # detect poles in a thread beside odometry (same result, less wall time)
  odometry:
    voxel_size_m: 2.0        # KISS-ICP voxel size (m)
    max_range_m: 60.0        # points farther from the sensor unused (m)
    min_range_m: 3.0         # points nearer unused (m; the own train)
    max_iterations: 8        # ICP iterations per scan (15 cost 13 % more CPU, same ATE)
    convergence: 0.001       # ICP convergence criterion
    threads: 1               # ICP threads (0: all cores); 2 were no faster on 2 shared cores, same trajectory
    min_forward_info: 0.02   # forward information per keypoint below which a scan is degenerate
    ground_clearance_m: 0.4  # points this close above the local ground left out of ICP (0: off; the ground's rings stall ICP at low speed)
    min_above_ground: 200    # fewer points above the ground: ICP keeps the whole scan
    slow_refine_m: 1.0       # forward motion per scan below which it is measured point to plane (0: off; a fixed beam pattern holds ICP at low speed)
    slow_max_drop: 0.1       # the slow refinement takes at most this share of ICP's forward motion off it (near 1 m a scan ICP followed a lowered motion down)
    keyframe_m: 3.0          # the slow refinement's keyframe is renewed after this much motion (m)
    fine_refine: true        # faster scans: forward motion refined point to plane against the last scan (ICP ran 0.1 % short)
    deskew: true             # undo the sweep's motion (constant velocity)
    sweep_start_deg: null    # azimuth of the first column (deg, +left; 180: behind, as Ouster);
    sweep_deg: null          #   azimuth swept clockwise per period; null: the trip's sensor, else 180 / 360
  filter:
    particles: 800           # number of particles
    a0_m: 0.02               # along-track noise std per scan (m)
    a1: 0.02                 # along-track noise per metre moved
    degenerate_a0_m: 0.15    # a0 while odometry is degenerate (m)
    degenerate_a1: 0.1       # a1 while odometry is degenerate
    lat_std_m: 0.03          # lateral random walk per scan (m)
    lat_max_m: 1.0           # largest lateral offset (m)
    init_radius_m: 15.0      # least radius around the first fix
    init_sigmas: 3.0         # radius in fix std when larger
    start_weighed: true      # the particles drawn at the start weighed by the fix they start at
    start_floor: 0.01        # least start weight, the best one's 1 (a fix may be worse than it says)
    resample_ratio: 0.5      # resample when N_eff/N is below
    recover_after: 3         # disagreeing good fixes before re-injecting
    recover_gate_m: 12.0     # a fix this far disagrees (m)
    inject_fraction: 0.3     # particles re-drawn on recovery
    reseed_fraction: 0.02    # particles moved along the estimate's track per scan with poles
    reseed_radius_m: 15.0    # as far ahead or behind (m)
    reseed_weight: 0.001     # their weight against the particles' mean weight (they must earn it)
    reseed_max_spread_m: 100.0  # no reseeding while the particles spread wider (m; 100: always)
    heading_window_m: 6.0    # half window of the smoothed heading
    group_radius_m: 20.0     # m, particles pooled into the estimate (near the heaviest, same track and way)
    motion_smoothing: 10.0   # scans over which the filter's speed is smoothed (replay)
    max_jump_m: 3.0          # a larger change per scan is a mode jump
    hop_fraction: 0.01       # share of particles offered a parallel track per scan (leaves a wrong track)
    hop_min_m: 2.5           # nearest parallel track offered (m)
    hop_max_m: 8.0           # farthest parallel track offered (m)
    hop_weight: 1.0          # weight factor of a hop (0.1: sticky starts; see bench results)
    hop_flip: 0.5            # share of hops that also reverse the direction, only while standing
    flip_below_m: 0.05       # hops reverse only while the scan's motion is below this (m; standing)
  measure:
    motion_scale_m: 0.3      # Cauchy scale of the position term (m)
    heading_scale_rad: 0.01  # Cauchy scale of the heading term
    tau_m: 1.0               # landmark rejection threshold tau (m)
    tau_spread: 0.5          # tau grows to this times the particle spread (initialisation)
    tau_max_m: 4.0           # largest tau while the particles spread (m)
    tau_variance: 0.25       # while tau is widened, this x tau is added as a std to the landmark variance
    map_sigma_m: 0.25        # std of map pole positions (m)
    landmark_temper: 0.4     # power on the landmark likelihood (correlated detections)
    scene_full_m: 0.0        # poles, tracks seen and bend weigh fully from this motion a scan (m), in proportion below (0: always fully; 1: standing starts, docs/localization.md)
    gnss_bias_m: 2.0         # added to a fix's std (m)
    gnss_still_share: 0.05   # least share of a fix's term while the scene weighs less (a standing receiver's fixes share one bias)
    gnss_max_std_m: 3.0      # fixes with a larger std are not used
    gnss_interval_s: 1.0     # least time between fixes used (their errors correlate)
    gnss_dense_spread_m: 3.0 # while the particles spread wider, every fix is used (m)
    gnss_scatter_scans: 100  # scans over which the cross-track scatter of fixes is measured (0: off)
    gnss_scatter_gain: 0.0   # cross-track variance per unit of excess scatter (32: see bench results)
    gnss_tau_s: 0.0          # correlation time of the fixes' bias (s; 0: fixes independent; 5 tried, not kept)
  tracks_seen:               # the neighbour track seen beside the train (railseg/localization/tracks_seen.py)
    weight: 0.3              # weight of the term per scan (0: off, not run)
    sigma_m: 0.5             # m, std of a seen track's offset against the map
    cap_m: 1.5               # m, largest distance counted (bounds the term per scan)
    min_along_m: 3.0         # m, nearest points used, ahead and behind
    max_along_m: 25.0        # m, farthest points used (curves blur the histogram)
    max_lateral_m: 9.5       # m, widest points used to each side
    max_height_m: 2.5        # m, points this far above the window's 5 % height are dropped
    bin_m: 0.1               # m, bin of the lateral histogram
    contrast_m: 0.3          # m, a rail head's bin is compared with the bins this far beside
    min_gap_m: 2.5           # m, nearest neighbour track looked for
    max_gap_m: 8.5           # m, farthest neighbour track looked for
    min_score: 12.0          # metres along (1 m cells) of rail-head candidates both rails need
    hold_m: 30.0             # m, a side's last seen track is kept until the train moved this far
  bend:                      # the way the own track bends ahead, against the map (railseg/localization/bend.py)
    weight: 0.3              # weight of the term per scan (0: off, not run)
    sigma: 0.00015           # 1/m, std of the map's bend c of y = a + b x + c x^2 (OSM meander)
    cap: 3.0                 # largest normalised residual counted (bounds the term per scan)
    min_along_m: 3.0         # m, nearest rail-head candidates used, ahead and behind
    max_along_m: 40.0        # m, farthest candidates used
    max_lateral_m: 4.0       # m, widest candidates used to each side
    max_height_m: 2.5        # m, points this far above the window's 5 % height are dropped
    fit_gate_m: 0.15         # m, candidates farther than this off the last fit are dropped
    min_points: 40           # fewest candidates of a fit
    min_reach_m: 12.0        # m, least extent along of the candidates of a fit
    switch_m: 80.0           # m, particles this near a map switch get no bend term
  evaluation:
    track_tolerance_m: 1.5   # truth this near the estimate's edge counts as on that track (m)
