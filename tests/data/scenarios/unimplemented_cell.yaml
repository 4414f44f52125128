# A cell the loader knows but cellmate does not implement yet: check and run refuse it.
name: unimplemented
cell: rzeppa_assembly
duration: 1
