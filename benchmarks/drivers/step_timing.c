/* benchmarks/bench_batch.py: ns per SMC(step) over NSETS pseudo-random input sets (xorshift, the
 * same sets for every build), `steps` steps per rep; one line per rep. The real type is the
 * build's (double or float). */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include SMC_HEADER

typedef SMC(real_t) real;
#define NSETS 1024
static real ys[NSETS][SMC_M(NY)], refs[NSETS][SMC_M(NREF)];

static double uniform(unsigned long long *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return (double)(*s >> 11) / 9007199254740992.0;
}

int main(int argc, char **argv)
{
    long steps = argc > 1 ? strtol(argv[1], NULL, 10) : 1000000L, k;
    int reps = argc > 2 ? atoi(argv[2]) : 1, i, r;
    unsigned long long s = 88172645463325252ULL;
    SMC(ctl_t) c;
    real u[SMC_M(N)];
    double acc = 0.0;
    for (k = 0; k < NSETS; ++k) {
        for (i = 0; i < SMC_M(NY); ++i) ys[k][i] = (real)(0.4 * uniform(&s) - 0.2);
        for (i = 0; i < SMC_M(NREF); ++i) refs[k][i] = (real)(0.4 * uniform(&s) - 0.2);
    }
    SMC(init)(&c);
    for (r = 0; r < reps; ++r) {
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (k = 0; k < steps; ++k) {
            SMC(step)(&c, ys[k & (NSETS - 1)], refs[k & (NSETS - 1)], u);
            acc += (double)u[0];
        }
        clock_gettime(CLOCK_MONOTONIC, &t1);
        printf("%.3f\n", ((double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec)) / (double)steps);
    }
    fprintf(stderr, "%g\n", acc);
    return 0;
}
