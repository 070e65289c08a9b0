"""Quality on held-out synthetic data: IoU of the segmenters, poles in scans, localization."""
