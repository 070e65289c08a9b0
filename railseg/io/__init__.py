"""File formats: LAS/LAZ tiles, scan sequences and maps."""
