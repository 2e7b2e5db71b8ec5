/* smcgen's generated M, C, G timed in compiled C (benchmarks/bench_pinocchio.py).
 *
 * Linked with two copies of the model functions, compiled with the same flags: sm_* and, with
 * -ffp-contract=fast, smf_*. mcg_config.h (written by the script) defines NJ.
 * Usage: mcg_driver REPS ROUNDS; prints "name best median" (ns per call over the rounds) for
 * M, C, G and M + C + G of both copies. Rounds interleave the functions, REPS calls each, over
 * POOL random states.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "mcg_config.h"

#define POOL 64
#define MAXROUNDS 1000
#define NFUN 6

void sm_M(const double q[], double out[]);
void sm_C(const double q[], const double qd[], double out[]);
void sm_G(const double q[], double out[]);
void smf_M(const double q[], double out[]);
void smf_C(const double q[], const double qd[], double out[]);
void smf_G(const double q[], double out[]);

static double q[POOL][NJ], qd[POOL][NJ], out[NJ * NJ];
static volatile double sink;
static const char *names[NFUN] = {"M", "C", "G", "M+fma", "C+fma", "G+fma"};

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static void call(int k, int i) {
  switch (k) {
    case 0: sm_M(q[i], out); break;
    case 1: sm_C(q[i], qd[i], out); break;
    case 2: sm_G(q[i], out); break;
    case 3: smf_M(q[i], out); break;
    case 4: smf_C(q[i], qd[i], out); break;
    default: smf_G(q[i], out); break;
  }
}

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  int reps = argc > 1 ? atoi(argv[1]) : 2000, rounds = argc > 2 ? atoi(argv[2]) : 100, i, k, r;
  static double t[NFUN + 2][MAXROUNDS];
  if (rounds > MAXROUNDS) rounds = MAXROUNDS;
  srand(1);
  for (i = 0; i < POOL; ++i)
    for (k = 0; k < NJ; ++k) {
      q[i][k] = 6.0 * rand() / RAND_MAX - 3.0;
      qd[i][k] = 2.0 * rand() / RAND_MAX - 1.0;
    }
  for (r = 0; r < rounds; ++r) {
    for (k = 0; k < NFUN; ++k) {
      int f = (k + r) % NFUN;
      double t0 = now();
      for (i = 0; i < reps; ++i) {
        call(f, i % POOL);
        sink = sink + out[0];
      }
      t[f][r] = (now() - t0) / reps;
    }
    /* the sum per round: M + C + G as one caller would see it */
    t[NFUN][r] = t[0][r] + t[1][r] + t[2][r];
    t[NFUN + 1][r] = t[3][r] + t[4][r] + t[5][r];
  }
  for (k = 0; k < NFUN + 2; ++k) {
    qsort(t[k], (size_t)rounds, sizeof(double), cmp);
    printf("%s\t%.2f\t%.2f\n", k < NFUN ? names[k] : k == NFUN ? "MCG" : "MCG+fma", t[k][0], t[k][rounds / 2]);
  }
  return 0;
}
