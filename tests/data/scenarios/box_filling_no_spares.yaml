# Overlay on scenarios/box_filling.yaml: the co-worker's six spares left out (they lie between the co-worker and the
# box; tests/cells/box_filling_{moved,resume,layer}.sh do not need them).
objects:
  - {id: spare1, remove: true}
  - {id: spare2, remove: true}
  - {id: spare3, remove: true}
  - {id: spare4, remove: true}
  - {id: spare5, remove: true}
  - {id: spare6, remove: true}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
