/* benchmarks/bench_spine.py: times SMC(step), CasADi's generated code of the same law, and the
 * bare smcgen law (spine_law_only.c), over NSETS precomputed input sets.
 * The timed functions live in other translation units (no LTO), and every result feeds a
 * sum that is printed, so the compiler can neither inline nor drop the calls.
 *
 * Compiled with, besides the robot macros: -DNSETS (a power of two), -DNARG (inputs of the
 * CasADi function), -DCAS_FN (its name), -DCAS_PARAMS (its parameter inputs, default values,
 * comma-separated), -DCAS_OFFSETS (where input j starts in CAS_PARAMS, j = 0 .. NARG-1) and
 * -DHAVE_LAW_ONLY (0 when the step's law call was not found). */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include SMC_HEADER
#include "law_casadi.h"

#define NY SMC_M(NY)
#define NREF SMC_M(NREF)
#define NU SMC_M(N)
#define CAS_WORK(fn) CAS_WORK_(fn)
#define CAS_WORK_(fn) fn##_work

void bench_law_only(const double y[], const double ref[], const SMC(params_t) *p, double u_raw[], double s[]);

static double Y[NSETS][NY], REF[NSETS][NREF];
static const double CAS_PARAM_VALUES[] = {CAS_PARAMS};
static const int CAS_OFFSET[NARG] = {CAS_OFFSETS};
volatile double sink;

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static SMC(ctl_t) ctl;
static const casadi_real *cas_arg[64];
static casadi_real *cas_res[64];
static casadi_int *cas_iw;
static casadi_real *cas_w;
static double cas_u_raw[NU], cas_s[NU];

static void casadi_setup(void)
{
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    int j;
    CAS_WORK(CAS_FN)(&sz_arg, &sz_res, &sz_iw, &sz_w);
    if (sz_arg > 64 || sz_res > 64) {
        fprintf(stderr, "casadi work sizes too large\n");
        exit(1);
    }
    cas_iw = malloc(sizeof(casadi_int) * (size_t)(sz_iw + 1));
    cas_w = malloc(sizeof(casadi_real) * (size_t)(sz_w + 1));
    for (j = 2; j < NARG; ++j) {
        cas_arg[j] = CAS_PARAM_VALUES + CAS_OFFSET[j];
    }
    cas_res[0] = cas_u_raw;
    cas_res[1] = cas_s;
}

static double run_step(long n)
{
    double u[NU], acc = 0.0, t0 = now();
    long i;
    for (i = 0; i < n; ++i) {
        long k = i & (NSETS - 1);
        SMC(step)(&ctl, Y[k], REF[k], u);
        acc += u[0];
    }
    t0 = now() - t0;
    sink += acc;
    return t0;
}

static double run_law_only(long n)
{
    double u_raw[NU], s[NU], acc = 0.0, t0 = now();
    long i;
    for (i = 0; i < n; ++i) {
        long k = i & (NSETS - 1);
        bench_law_only(Y[k], REF[k], &ctl.params, u_raw, s);
        acc += u_raw[0];
    }
    t0 = now() - t0;
    sink += acc;
    return t0;
}

static double run_casadi(long n)
{
    double acc = 0.0, t0 = now();
    long i;
    for (i = 0; i < n; ++i) {
        long k = i & (NSETS - 1);
        cas_arg[0] = Y[k];
        cas_arg[1] = REF[k];
        CAS_FN(cas_arg, cas_res, cas_iw, cas_w, 0);
        acc += cas_u_raw[0];
    }
    t0 = now() - t0;
    sink += acc;
    return t0;
}

static double rel(double a, double b) { return fabs(a - b) / fmax(1.0, fabs(b)); }

/* Same outputs from all implementations on every input set (u_raw and s before clipping). */
static void check(void)
{
    double d_cas = 0.0, d_law = 0.0, u[NU], u_raw[NU], s[NU];
    int k, j, saturated = 0;
    for (k = 0; k < NSETS; ++k) {
        int st = SMC(step)(&ctl, Y[k], REF[k], u);
        saturated += (st & SMC_M(STATUS_SATURATED)) != 0;
        cas_arg[0] = Y[k];
        cas_arg[1] = REF[k];
        CAS_FN(cas_arg, cas_res, cas_iw, cas_w, 0);
        bench_law_only(Y[k], REF[k], &ctl.params, u_raw, s);
        for (j = 0; j < NU; ++j) {
            d_cas = fmax(d_cas, fmax(rel(ctl.u_raw[j], cas_u_raw[j]), rel(ctl.s[j], cas_s[j])));
            d_law = fmax(d_law, fmax(rel(ctl.u_raw[j], u_raw[j]), rel(ctl.s[j], s[j])));
        }
    }
    printf("CHECK %.17g %.17g %d %d\n", d_cas, HAVE_LAW_ONLY ? d_law : 0.0, saturated, NSETS);
}

int main(int argc, char **argv)
{
    /* driver INPUTS MODE N REPS; MODE: all (check, warm up, interleaved reps) or one of
     * step|law|casadi (just N calls REPS times: for callgrind). */
    static const char *names[3] = {"step", "law", "casadi"};
    double (*runs[3])(long) = {run_step, run_law_only, run_casadi};
    FILE *f;
    long n;
    int reps, r, v, k;
    if (argc != 5) {
        fprintf(stderr, "usage: %s INPUTS MODE N REPS\n", argv[0]);
        return 2;
    }
    f = fopen(argv[1], "rb");
    if (f == NULL) {
        perror(argv[1]);
        return 1;
    }
    for (k = 0; k < NSETS; ++k) {
        if (fread(Y[k], sizeof(double), NY, f) != NY || fread(REF[k], sizeof(double), NREF, f) != NREF) {
            fprintf(stderr, "short input file\n");
            return 1;
        }
    }
    fclose(f);
    n = atol(argv[3]);
    reps = atoi(argv[4]);
    SMC(init)(&ctl);
    casadi_setup();
    if (strcmp(argv[2], "all") == 0) {
        int nv = 3;
        check();
        for (v = 0; v < nv; ++v) {
            if (v == 1 && !HAVE_LAW_ONLY) continue;
            runs[v](n / 5 + 1); /* warm-up: caches, branch predictors, clock ramp-up */
        }
        for (r = 0; r < reps; ++r) {
            for (k = 0; k < nv; ++k) {
                v = (r + k) % nv; /* rotate the order from rep to rep */
                if (v == 1 && !HAVE_LAW_ONLY) continue;
                printf("TIME %s %d %.9f\n", names[v], r, runs[v](n));
            }
        }
    } else {
        for (v = 0; v < 3 && strcmp(argv[2], names[v]) != 0; ++v) {
        }
        if (v == 3) {
            fprintf(stderr, "unknown mode %s\n", argv[2]);
            return 2;
        }
        for (r = 0; r < reps; ++r) {
            runs[v](n);
        }
    }
    printf("SINK %g\n", sink);
    return 0;
}
