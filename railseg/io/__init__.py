"""File I/O: LAS/LAZ/COPC tiles read and written (:mod:`.las`), tile folders and output names
(:mod:`.paths`), atomic writes and stale temporaries (:mod:`.atomic`)."""
