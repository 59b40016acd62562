"""Ride: ISO 8608 roads, the ISO 2631-1 weightings and evaluation of records, the seat's
accelerations, the stationary ride measures (comfort, road holding, travel)."""
