"""Train localization on a rail map: OSM rail graph, pole landmarks, ground truth from GNSS.

See docs/architecture.md ("Maps", "File formats") and the README.
"""
