/* Shared by the benchmark drivers: a monotonic clock and interleaved rounds of timed calls. */
#ifndef SMCGEN_BENCH_TIMING_H
#define SMCGEN_BENCH_TIMING_H

#include <stdlib.h>
#include <time.h>

static volatile double timing_sink;

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* t[f * rounds + r] = ns per call of function f in round r: reps calls call(f, i % pool), after
 * each of which *probe (the output's first entry) is read, so no call can be dropped. The order
 * rotates every round, so that no function always runs after the same one. */
static void time_interleaved(int nfun, int reps, int rounds, int pool, void (*call)(int f, int i),
                             const double *probe, double *t) {
  int r, k, i;
  for (r = 0; r < rounds; ++r)
    for (k = 0; k < nfun; ++k) {
      int f = (k + r) % nfun;
      double t0 = now();
      for (i = 0; i < reps; ++i) {
        call(f, i % pool);
        timing_sink = timing_sink + *probe;
      }
      t[f * rounds + r] = (now() - t0) / reps;
    }
}

/* Sort each function's rounds: then t[f * rounds] is its best, t[f * rounds + rounds / 2] its median. */
static void sort_rounds(int nfun, int rounds, double *t) {
  int k;
  for (k = 0; k < nfun; ++k) qsort(t + k * rounds, (size_t)rounds, sizeof(double), cmp_double);
}

#endif
