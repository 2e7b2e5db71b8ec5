/* How long one scalar floating-point operation takes on this core: the yardstick of
 * docs/scaling.md's "how close to the limit" columns (benchmarks/bench_anchor.py builds and runs
 * it in the same run as the functions it measures).
 *
 * Compile scalar and uncontracted, so that every counted operation is one instruction:
 *   cc -O2 -fno-tree-vectorize -ffp-contract=off calibrate.c -lm
 * Prints ns per operation, best of ROUNDS rounds:
 *   chain  a dependent chain of multiplies and adds (latency-bound: no two at once)
 *   addmul eight independent chains of multiplies and adds (throughput-bound, one core, no SIMD)
 *   div    eight independent divisions
 *   sincos eight independent sin and cos pairs of one argument each (gcc makes each pair one
 *          libm sincos call, as it does in the generated code)
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define N 1000000
#define LANES 8

static volatile double seed_a = 0.999999, seed_b = 1e-7, seed_c = 0.5;
static volatile double sink;

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static double chain(void) { /* 2 operations per iteration, each waiting for the last */
  double a = seed_a, b = seed_b, x = seed_c;
  long i;
  for (i = 0; i < N; ++i) x = x * a + b;
  sink = x;
  return 2.0 * N;
}

/* Eight named lanes (not an array), so that they live in registers. */
#define LANES8(s) s(0) s(1) s(2) s(3) s(4) s(5) s(6) s(7)
#define DECL(j) double x##j = seed_c + j;
#define ADDMUL(j) x##j = x##j * a + b;
#define DIV(j) x##j = c / x##j;
#define KEEP(j) sink = x##j;

static double addmul(void) { /* 2 operations per lane and iteration */
  double a = seed_a, b = seed_b;
  long i;
  LANES8(DECL)
  for (i = 0; i < N; ++i) {
    LANES8(ADDMUL)
  }
  LANES8(KEEP)
  return 2.0 * N * LANES;
}

static double divide(void) { /* x -> c / x: a 2-cycle, so the values stay put */
  double c = seed_c;
  long i;
  LANES8(DECL)
  for (i = 0; i < N / 4; ++i) {
    LANES8(DIV)
  }
  LANES8(KEEP)
  return (double)(N / 4) * LANES;
}

static double sine(void) { /* arguments independent of the results: throughput, not latency */
  double s = 0.0, b = seed_b;
  long i;
  int j;
  for (i = 0; i < N / 16; ++i)
    for (j = 0; j < LANES; ++j) {
      double x = (double)(i * LANES + j) * b;
      s += sin(x) * cos(x);
    }
  sink = s;
  return (double)(N / 16) * LANES;
}

int main(int argc, char **argv) {
  int rounds = argc > 1 ? atoi(argv[1]) : 15, r, k;
  double (*tests[4])(void) = {chain, addmul, divide, sine};
  const char *names[4] = {"chain", "addmul", "div", "sincos"};
  double best[4] = {1e300, 1e300, 1e300, 1e300};
  for (r = 0; r < rounds; ++r)
    for (k = 0; k < 4; ++k) {
      double t0 = now(), ops = tests[k]();
      double ns = (now() - t0) / ops;
      if (ns < best[k]) best[k] = ns;
    }
  for (k = 0; k < 4; ++k) printf("%s\t%.4f\n", names[k], best[k]);
  return 0;
}
