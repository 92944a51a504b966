"""Robots behind one interface (:class:`.base.Robot`): the 3-PUU (:mod:`.puu3`, its SDF written by
:mod:`.puu3_model`) and serial robots from an SDF model (:mod:`.serial`). Models are found in the
installed ``kdhd_drake.models`` package (:mod:`.model_files`)."""
