# Benchmarks: one small library per benchmark, registered on `pbd bench` by apps/.
