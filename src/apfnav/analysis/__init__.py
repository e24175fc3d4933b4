"""Analysis: the result objects of a run and the follower's settling."""
