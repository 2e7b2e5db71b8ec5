/* smcgen's generated M, C, G and the fused MCG timed in compiled C (benchmarks/bench_pinocchio.py).
 *
 * Linked with two copies of the model functions, compiled with the same flags: sm_* and, with
 * -ffp-contract=fast, smf_*. mcg_config.h (written by the script) defines NJ.
 * Usage: mcg_driver REPS ROUNDS; prints "name best median" (ns per call over the rounds) for
 * M, C, G, MCG (one call, the three outputs) and M+C+G (the sum of the three separate calls in
 * each round) of both copies. Rounds interleave the functions, REPS calls each, over POOL random
 * states.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>

#include "mcg_config.h"
#include "timing.h"

#define POOL 64
#define MAXROUNDS 1000
#define NFUN 8

void sm_M(const double q[], double out[]);
void sm_C(const double q[], const double qd[], double out[]);
void sm_G(const double q[], double out[]);
void sm_MCG(const double q[], const double qd[], double M[], double C[], double G[]);
void smf_M(const double q[], double out[]);
void smf_C(const double q[], const double qd[], double out[]);
void smf_G(const double q[], double out[]);
void smf_MCG(const double q[], const double qd[], double M[], double C[], double G[]);

/* out is the probe the timing loop reads: M's (or C's, G's) first entry; MCG writes M there. */
static double q[POOL][NJ], qd[POOL][NJ], out[NJ * NJ], out_c[NJ * NJ], out_g[NJ];
static const char *names[NFUN] = {"M", "C", "G", "MCG", "M+fma", "C+fma", "G+fma", "MCG+fma"};

static void call(int k, int i) {
  switch (k) {
    case 0: sm_M(q[i], out); break;
    case 1: sm_C(q[i], qd[i], out); break;
    case 2: sm_G(q[i], out); break;
    case 3: sm_MCG(q[i], qd[i], out, out_c, out_g); break;
    case 4: smf_M(q[i], out); break;
    case 5: smf_C(q[i], qd[i], out); break;
    case 6: smf_G(q[i], out); break;
    default: smf_MCG(q[i], qd[i], out, out_c, out_g); break;
  }
}

int main(int argc, char **argv) {
  int reps = argc > 1 ? atoi(argv[1]) : 2000, rounds = argc > 2 ? atoi(argv[2]) : 100, i, k, r;
  static double t[(NFUN + 2) * MAXROUNDS];
  if (rounds > MAXROUNDS) rounds = MAXROUNDS;
  srand(1);
  for (i = 0; i < POOL; ++i)
    for (k = 0; k < NJ; ++k) {
      q[i][k] = 6.0 * rand() / RAND_MAX - 3.0;
      qd[i][k] = 2.0 * rand() / RAND_MAX - 1.0;
    }
  time_interleaved(NFUN, reps, rounds, POOL, call, out, t);
  /* the sum per round: M + C + G as a caller of the three separate functions sees it */
  for (r = 0; r < rounds; ++r) {
    t[NFUN * rounds + r] = t[r] + t[rounds + r] + t[2 * rounds + r];
    t[(NFUN + 1) * rounds + r] = t[4 * rounds + r] + t[5 * rounds + r] + t[6 * rounds + r];
  }
  sort_rounds(NFUN + 2, rounds, t);
  for (k = 0; k < NFUN + 2; ++k)
    printf("%s\t%.2f\t%.2f\n", k < NFUN ? names[k] : k == NFUN ? "M+C+G" : "M+C+G+fma", t[k * rounds],
           t[k * rounds + rounds / 2]);
  return 0;
}
