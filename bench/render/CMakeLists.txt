# renderer bench
