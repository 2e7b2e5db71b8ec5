/* benchmarks/bench_scaling.py: ns per call of SMC(M), SMC(C), SMC(G) and SMC(step), the best of
 * `rounds` rounds of `reps` calls over POOL random states (robust to a busy machine). Prints the
 * four figures on one line. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include SMC_HEADER

#define POOL 64
#define NJ SMC_M(N)

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e9 + t.tv_nsec;
}

int main(int argc, char **argv)
{
    int reps = argc > 1 ? atoi(argv[1]) : 2000, rounds = argc > 2 ? atoi(argv[2]) : 200, i, r, k;
    static double q[POOL][NJ], qd[POOL][NJ], y[POOL][SMC_M(NY)], ref[POOL][SMC_M(NREF)];
    static double M[NJ * NJ], C[NJ * NJ], G[NJ], u[NJ];
    double best[4] = {1e300, 1e300, 1e300, 1e300}, sink = 0;
    SMC(ctl_t) ctl;
    srand(1);
    for (i = 0; i < POOL; ++i) {
        for (k = 0; k < NJ; ++k) {
            q[i][k] = 6.0 * rand() / RAND_MAX - 3.0;
            qd[i][k] = 2.0 * rand() / RAND_MAX - 1.0;
        }
        for (k = 0; k < SMC_M(NY); ++k) y[i][k] = 0.2 * rand() / RAND_MAX - 0.1;
        for (k = 0; k < SMC_M(NREF); ++k) ref[i][k] = 0.2 * rand() / RAND_MAX - 0.1;
    }
    SMC(init)(&ctl);
    for (r = 0; r < rounds; ++r) {
        double t[5];
        t[0] = now();
        for (i = 0; i < reps; ++i) { SMC(M)(q[i % POOL], M); sink += M[0]; }
        t[1] = now();
        for (i = 0; i < reps; ++i) { SMC(C)(q[i % POOL], qd[i % POOL], C); sink += C[1]; }
        t[2] = now();
        for (i = 0; i < reps; ++i) { SMC(G)(q[i % POOL], G); sink += G[0]; }
        t[3] = now();
        for (i = 0; i < reps; ++i) { SMC(step)(&ctl, y[i % POOL], ref[i % POOL], u); sink += u[0]; }
        t[4] = now();
        for (k = 0; k < 4; ++k) if ((t[k + 1] - t[k]) / reps < best[k]) best[k] = (t[k + 1] - t[k]) / reps;
    }
    printf("%.2f %.2f %.2f %.2f %g\n", best[0], best[1], best[2], best[3], sink * 0.0);
    return 0;
}
