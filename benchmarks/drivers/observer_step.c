/* benchmarks/bench_observer.py: us per SMC(step) in closed-loop order on the A2 sine reference
 * (q_d = 0.2 sin(pi t) and its derivatives) with a measurement a little off it, so that an
 * observer's state evolves as in service; `steps` steps per rep, one line per rep. */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include SMC_HEADER

int main(int argc, char **argv)
{
    static SMC(ctl_t) ctl;
    SMC(real_t) y[SMC_M(NY)], ref[SMC_M(NREF)], u[SMC_M(N)];
    long steps = argc > 1 ? atol(argv[1]) : 100000, k;
    int j, reps = argc > 2 ? atoi(argv[2]) : 1, r;
    double sum = 0.0;
    SMC(init)(&ctl);
    for (r = 0; r < reps; ++r) {
        struct timespec a, b;
        SMC(reset)(&ctl);
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (k = 0; k < steps; ++k) {
            double t = 1e-3 * (double)(k % 4000), s = sin(3.141592653589793 * t), c = cos(3.141592653589793 * t);
            for (j = 0; j < SMC_M(N); ++j) {
                ref[j] = 0.2 * s;
                ref[SMC_M(N) + j] = 0.2 * 3.141592653589793 * c;
                ref[2 * SMC_M(N) + j] = -0.2 * 9.869604401089358 * s;
                ref[3 * SMC_M(N) + j] = -0.2 * 31.006276680299816 * c;
            }
            for (j = 0; j < SMC_M(NY); ++j) {
                y[j] = ref[j] + 1e-4 * sin(0.37 * (double)k + j);
            }
            SMC(step)(&ctl, y, ref, u);
            sum += u[0];
        }
        clock_gettime(CLOCK_MONOTONIC, &b);
        printf("%.6f\n", ((double)(b.tv_sec - a.tv_sec) * 1e9 + (double)(b.tv_nsec - a.tv_nsec)) / (double)steps / 1e3);
    }
    fprintf(stderr, "checksum %g\n", sum);
    return 0;
}
