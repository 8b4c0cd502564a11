// pbd/core/statistics.h -- the summary statistics every report of the project uses, so
// that "median" and "p90" mean the same thing in every table.
//
// Percentile definition: linear interpolation between the closest ranks, the
// definition 7 of Hyndman and Fan, "Sample Quantiles in Statistical Packages" (The
// American Statistician 50(4), 1996), which is also NumPy's and R's default. For the
// n sorted values x_0 <= ... <= x_{n-1} and q in [0, 1], with h = q (n - 1):
//   percentile(q) = x_floor(h) + (h - floor(h)) (x_floor(h)+1 - x_floor(h)).
// So percentile(0) is the minimum, percentile(1) the maximum, and percentile(0.5) the
// median (the mean of the two middle values when n is even).
//
// Empty input: every function returns 0 (a report of nothing measured prints 0 with
// its count of 0 beside it).
#pragma once

#include <vector>

namespace pbd {

// q in [0, 1] (clamped); `values` is copied and sorted. NaNs are not allowed.
double percentile(std::vector<double> values, double q);
// percentile(values, 0.5).
double median(std::vector<double> values);
// Arithmetic mean.
double mean(const std::vector<double>& values);
// The largest value.
double maxValue(const std::vector<double>& values);

}  // namespace pbd
