"""Labels of train-LiDAR scans (``railseg segment-scans``): the scan layout and pole instances
(:mod:`.labels`), and after the network the pole verifier (:mod:`.pole_verify`, its features in
:mod:`.pole_scores`) and the merge of portal legs (:mod:`.pole_portals`)."""
