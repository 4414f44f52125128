# The smallest valid scenario: every other key takes its default.
name: minimal
cell: demo
duration: 1
