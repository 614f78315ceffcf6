"""Gymnasium environments for the skillweave unicycle (TurtleBot3) simulator."""
