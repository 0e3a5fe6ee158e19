/* STREAM triad a[i] = b[i] + s c[i] (McCalpin's kernel): the machine's sustainable memory
 * bandwidth, against which the solver's assembly and Krylov bandwidths are reported.
 * Usage: stream_triad [n_doubles] [repeats]; prints best and median GB/s as JSON. */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>

static int compare(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

int main(int argc, char** argv) {
  const long n = argc > 1 ? atol(argv[1]) : 1L << 25;
  const int repeats = argc > 2 ? atoi(argv[2]) : 20;
  double* a = malloc(n * sizeof(double));
  double* b = malloc(n * sizeof(double));
  double* c = malloc(n * sizeof(double));
  double* rate = malloc(repeats * sizeof(double));
#pragma omp parallel for schedule(static)
  for (long i = 0; i < n; ++i) a[i] = 0.0, b[i] = 1.0, c[i] = 2.0;
  for (int r = 0; r < repeats; ++r) {
    const double t0 = omp_get_wtime();
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) a[i] = b[i] + 3.0 * c[i];
    const double t = omp_get_wtime() - t0;
    rate[r] = 3.0 * sizeof(double) * n / t / 1e9; /* two reads and one write */
  }
  qsort(rate, repeats, sizeof(double), compare);
  printf("{\"threads\": %d, \"n\": %ld, \"best_GBs\": %.3f, \"median_GBs\": %.3f, \"check\": %.1f}\n",
         omp_get_max_threads(), n, rate[repeats - 1], rate[repeats / 2], a[n / 2]);
  free(a), free(b), free(c), free(rate);
  return 0;
}
