"""Runs over a survey of many tiles: the catalogue of a folder (:mod:`.catalog`), the plan of
which tiles to write (:mod:`.runplan`), resume state (:mod:`.manifest`), the runs in-process,
in a process pool (:mod:`.batch`) or on Dask (:mod:`.dask_run`), and the command's run and
its summary (:mod:`.run`)."""
