"""Batch evaluation over HTTP: ``psalmv eval`` submits a suite of jobs to the REST API,
polls them and writes results.csv, results.md and a plot. It is a client of the API only."""
