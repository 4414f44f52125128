# A cell the loader knows but cellmate does not implement yet: check and run refuse it.
name: unimplemented
cell: labor_fuselage
duration: 1
