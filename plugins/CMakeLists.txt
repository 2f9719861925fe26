# (filled in by the filter plugins work)
