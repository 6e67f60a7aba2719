"""PushChair on the policy side: perception (backrest frame, seat view), the belief, the episode
state, the behaviours, the tree and the policy. Imports nothing of the other task packages."""
