"""Distributed leader-follower formation flight (seed section 2.3)."""
