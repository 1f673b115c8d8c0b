"""The files of ``sim``, its only file I/O: the file primitives (:mod:`.files`: atomic writes,
temporary files, the capped reader of whole files, JSON-ready values), journals of checksummed
records (:mod:`.journal`), checksummed JSON entries of the result caches (:mod:`.entry`), a step
as a journal record (:mod:`.step_records`), the checkpoint (:mod:`.checkpoint`), the run folder
(:mod:`.run_folder`) and the run's outputs (:mod:`.outputs`).
"""
