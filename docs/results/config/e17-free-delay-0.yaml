# The speed references from the first free-rolling sample (docs/results.md "The uphill stop with
# both ideal sensors"): an experiment on the start on a grade, not a recommendation (free_delay
# keeps a released brake's lag out of the references).
observer:
  free_delay: 0.0
