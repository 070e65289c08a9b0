"""Development tools: training runs with their learning curves, checks of an idea, filter
re-runs on recorded sensing. Never run them on the held-out seeds of :mod:`bench.quality`."""
