"""Runs of many flights: batches of scenario files and the executors that fly them."""
