"""The rules an episode follows that are not the map: the battery, equation 1, dispatch (`select_robot`)."""
