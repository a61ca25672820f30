# no dem, no structures
# expect: given neither dem nor structures
name: empty
time:
  dt: 0.001
  end: 0.01
