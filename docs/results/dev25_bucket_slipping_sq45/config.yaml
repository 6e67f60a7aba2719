base: default
hug:
  squeeze_m: 0.045
