"""MoveBucket on the policy side: perception (rim, lip, handle clutter), the belief, the episode
state, the behaviours, the tree and the policy. Imports nothing of the other task packages."""
