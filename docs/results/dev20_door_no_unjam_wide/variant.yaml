# The --config of this run, on the code of test20_door/code.patch (its keys do not exist at HEAD).
base: default
motion:
  unjam_wide_m: 0.0
