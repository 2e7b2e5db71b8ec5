/* smcgen's model functions against Pinocchio's CppADCodeGen code, timed in one process.
 *
 * Built by benchmarks/bench_anchor.py from three kinds of source, all compiled with the same
 * flags: smcgen's M, C, G, nle, tau (emit_function, as `smcgen build` emits them) twice, as
 * sm_* and, with -ffp-contract=fast, smf_*; CppADCodeGen's F_forward_zero files twice, renamed
 * to cg_* and cgf_* by -D. anchor_config.h (written by the script) gives NJ, NQ and PIN_V: the
 * Pinocchio velocity index of each smcgen joint (only revolute and prismatic joints: NQ == NJ).
 *
 * Usage: anchor_driver REPS ROUNDS. Rounds interleave every function, REPS calls each, over
 * POOL random states; prints one line per function: name, best and median ns per call over the
 * rounds, then "check": the largest relative difference of each smcgen function from
 * CppADCodeGen's output over the pool, and "fma": of smcgen's contracted build from its plain one.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "anchor_config.h"
#include "timing.h"

#define POOL 64
#define MAXROUNDS 1000

typedef struct Array {
  void *data;
  unsigned long size;
  int sparse;
  const unsigned long *idx;
  unsigned long nnz;
} Array;

/* As CppADCodeGen's generated sources define it (passed by value, never used here). */
struct LangCAtomicFun {
  void *libModel;
  int (*forward)(void *libModel, int atomicIndex, int q, int p, const Array tx[], Array *ty);
  int (*reverse)(void *libModel, int atomicIndex, int p, const Array tx[], Array *px, const Array py[]);
};

typedef void cg_fn(double const *const *in, double *const *out, struct LangCAtomicFun atomic);

#define SM_DECLARE(p)                                                         \
  void p##M(const double q[], double out[]);                                  \
  void p##C(const double q[], const double qd[], double out[]);               \
  void p##G(const double q[], double out[]);                                  \
  void p##nle(const double q[], const double qd[], double out[]);             \
  void p##tau(const double q[], const double qd[], const double qdd[], double out[]);
SM_DECLARE(sm_)
SM_DECLARE(smf_)
cg_fn cg_M_forward_zero, cg_C_forward_zero, cg_G_forward_zero, cg_nle_forward_zero, cg_tau_forward_zero;
cg_fn cgf_M_forward_zero, cgf_C_forward_zero, cgf_G_forward_zero, cgf_nle_forward_zero, cgf_tau_forward_zero;

static double q[POOL][NJ], qd[POOL][NJ], qdd[POOL][NJ];
/* Pinocchio's input vectors: x = q, (q, v) or (q, v, a) in its joint order. */
static double xq[POOL][NQ], xqv[POOL][NQ + NJ], xqva[POOL][NQ + 2 * NJ];
static double out[NJ * NJ];

static void cg_call(cg_fn *f, const double *x, double *y) {
  struct LangCAtomicFun atomic = {0, 0, 0};
  double const *in[1];
  double *outs[1];
  in[0] = x;
  outs[0] = y;
  f(in, outs, atomic);
}

/* Function k of the table on pooled state i, written to out. */
enum { NFUN = 20 };
static const char *names[NFUN] = {
    "smcgen M", "smcgen C", "smcgen G", "smcgen nle", "smcgen tau",
    "smcgen+fma M", "smcgen+fma C", "smcgen+fma G", "smcgen+fma nle", "smcgen+fma tau",
    "cppadcg M", "cppadcg C", "cppadcg G", "cppadcg nle", "cppadcg tau",
    "cppadcg+fma M", "cppadcg+fma C", "cppadcg+fma G", "cppadcg+fma nle", "cppadcg+fma tau"};

static void call(int k, int i) {
  switch (k) {
    case 0: sm_M(q[i], out); break;
    case 1: sm_C(q[i], qd[i], out); break;
    case 2: sm_G(q[i], out); break;
    case 3: sm_nle(q[i], qd[i], out); break;
    case 4: sm_tau(q[i], qd[i], qdd[i], out); break;
    case 5: smf_M(q[i], out); break;
    case 6: smf_C(q[i], qd[i], out); break;
    case 7: smf_G(q[i], out); break;
    case 8: smf_nle(q[i], qd[i], out); break;
    case 9: smf_tau(q[i], qd[i], qdd[i], out); break;
    case 10: cg_call(cg_M_forward_zero, xq[i], out); break;
    case 11: cg_call(cg_C_forward_zero, xqv[i], out); break;
    case 12: cg_call(cg_G_forward_zero, xq[i], out); break;
    case 13: cg_call(cg_nle_forward_zero, xqv[i], out); break;
    case 14: cg_call(cg_tau_forward_zero, xqva[i], out); break;
    case 15: cg_call(cgf_M_forward_zero, xq[i], out); break;
    case 16: cg_call(cgf_C_forward_zero, xqv[i], out); break;
    case 17: cg_call(cgf_G_forward_zero, xq[i], out); break;
    case 18: cg_call(cgf_nle_forward_zero, xqv[i], out); break;
    default: cg_call(cgf_tau_forward_zero, xqva[i], out); break;
  }
}

/* Largest |smcgen+fma - smcgen| / max |smcgen| of function f (0..4) over the pool. */
static double check_fma(int f) {
  double worst = 0.0, ref[NJ * NJ];
  int i, a, size = (f == 0 || f == 1) ? NJ * NJ : NJ;
  for (i = 0; i < POOL; ++i) {
    double diff = 0.0, scale = 0.0;
    call(f, i);
    memcpy(ref, out, sizeof out);
    call(5 + f, i);
    for (a = 0; a < size; ++a) {
      diff = fmax(diff, fabs(out[a] - ref[a]));
      scale = fmax(scale, fabs(ref[a]));
    }
    worst = fmax(worst, diff / scale);
  }
  return worst;
}

/* Largest |smcgen - cppadcg| / max |cppadcg| of function f (0..4) over the pool. */
static double check(int f) {
  double worst = 0.0, ref[NJ * NJ], mine[NJ * NJ];
  int i, a, b;
  for (i = 0; i < POOL; ++i) {
    double diff = 0.0, scale = 0.0;
    call(f, i);
    memcpy(mine, out, sizeof out);
    call(10 + f, i);
    memcpy(ref, out, sizeof out);
    for (a = 0; a < NJ; ++a) {
      if (f == 0 || f == 1) {
        for (b = 0; b < NJ; ++b) {
          int pa = PIN_V[a], pb = PIN_V[b], idx;
          double r;
          if (f == 1) {
            r = ref[pa * NJ + pb];
          } else { /* CodeGenCRBA: the upper triangle, row by row */
            int lo = pa < pb ? pa : pb, hi = pa < pb ? pb : pa;
            idx = lo * NJ - lo * (lo - 1) / 2 + (hi - lo);
            r = ref[idx];
          }
          diff = fmax(diff, fabs(mine[a * NJ + b] - r));
          scale = fmax(scale, fabs(r));
        }
      } else {
        diff = fmax(diff, fabs(mine[a] - ref[PIN_V[a]]));
        scale = fmax(scale, fabs(ref[PIN_V[a]]));
      }
    }
    worst = fmax(worst, diff / scale);
  }
  return worst;
}

int main(int argc, char **argv) {
  int reps = argc > 1 ? atoi(argv[1]) : 2000, rounds = argc > 2 ? atoi(argv[2]) : 100, i, k;
  static double t[NFUN * MAXROUNDS];
  if (rounds > MAXROUNDS) rounds = MAXROUNDS;
  srand(1);
  for (i = 0; i < POOL; ++i) {
    for (k = 0; k < NJ; ++k) {
      q[i][k] = 4.0 * rand() / RAND_MAX - 2.0;
      qd[i][k] = 4.0 * rand() / RAND_MAX - 2.0;
      qdd[i][k] = 4.0 * rand() / RAND_MAX - 2.0;
    }
    for (k = 0; k < NJ; ++k) {
      int v = PIN_V[k];
      xq[i][v] = xqv[i][v] = xqva[i][v] = q[i][k];
      xqv[i][NQ + v] = xqva[i][NQ + v] = qd[i][k];
      xqva[i][NQ + NJ + v] = qdd[i][k];
    }
  }
  time_interleaved(NFUN, reps, rounds, POOL, call, out, t);
  sort_rounds(NFUN, rounds, t);
  for (k = 0; k < NFUN; ++k) printf("%s\t%.2f\t%.2f\n", names[k], t[k * rounds], t[k * rounds + rounds / 2]);
  printf("check");
  for (k = 0; k < 5; ++k) printf("\t%.3g", check(k));
  printf("\nfma");
  for (k = 0; k < 5; ++k) printf("\t%.3g", check_fma(k));
  printf("\n");
  return 0;
}
