"""Muscle paths (active points, lengths), batched geometry (sparse moment arms) and capacity
(force at full activation from the force-length curves)."""
