base: paper
grasp:
  style: hook            # diagnostic: default's hook grasp instead of the seed's pinch
