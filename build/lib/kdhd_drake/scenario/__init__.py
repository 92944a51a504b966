"""The scenario layer: the schema (:mod:`.schema`), the paper's case studies from the shipped YAML
(:mod:`.cases`), one resolve step (:mod:`.resolve`), the reference (:mod:`.reference`), the
diagram (:mod:`.diagram`) and the run with its signals (:mod:`.run`)."""
