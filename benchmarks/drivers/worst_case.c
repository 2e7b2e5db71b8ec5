/* benchmarks/bench_worst_case.py: the time of every one of `steps` SMC(step) calls, each on fresh
 * pseudo-random inputs (xorshift: y and ref uniform in +-0.2 on most steps; on one step in 16 a
 * wild one: +-10, so the law saturates; on one in 64 a NaN in y, so the command is held), timed
 * one by one with the x86 time-stamp counter (rdtsc, serialised by lfence) or, elsewhere,
 * clock_gettime. Writes the sorted per-step ticks' quantiles and, first, the same quantiles of an
 * empty timed region (the timer's own cost), in ticks; then ticks per ns, measured against
 * clock_gettime over the run.
 *   usage: worst_case STEPS   (stdout: "name p50 p90 p99 p99.9 p99.99 max" lines) */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include SMC_HEADER

#if defined(__x86_64__) || defined(__i386__)
#include <x86intrin.h>
static unsigned long long ticks(void)
{
    unsigned long long t;
    _mm_lfence();
    t = __rdtsc();
    _mm_lfence();
    return t;
}
#else
static unsigned long long ticks(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (unsigned long long)t.tv_sec * 1000000000ULL + (unsigned long long)t.tv_nsec;
}
#endif

typedef SMC(real_t) real;

static double uniform(unsigned long long *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return (double)(*s >> 11) / 9007199254740992.0;
}

static int cmp(const void *a, const void *b)
{
    const unsigned long long x = *(const unsigned long long *)a, y = *(const unsigned long long *)b;
    return (x > y) - (x < y);
}

static void report(const char *name, unsigned long long *t, long n)
{
    static const double q[] = {0.5, 0.9, 0.99, 0.999, 0.9999};
    int k;
    qsort(t, (size_t)n, sizeof(t[0]), cmp);
    printf("%s", name);
    for (k = 0; k < 5; ++k) {
        printf(" %llu", t[(long)(q[k] * (double)(n - 1))]);
    }
    printf(" %llu\n", t[n - 1]);
}

static double wall(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

int main(int argc, char **argv)
{
    const long steps = argc > 1 ? strtol(argv[1], NULL, 10) : 1000000L;
    unsigned long long *t = malloc(sizeof(unsigned long long) * (size_t)steps), s = 88172645463325252ULL, a, b;
    real y[SMC_M(NY)], ref[SMC_M(NREF)], u[SMC_M(N)];
    SMC(ctl_t) c;
    double acc = 0.0, w0, w1;
    long k;
    int i;
    SMC(init)(&c);
    for (k = 0; k < steps; ++k) { /* the timer alone */
        a = ticks();
        b = ticks();
        t[k] = b - a;
    }
    report("empty", t, steps);
    w0 = wall();
    a = ticks();
    for (k = 0; k < steps; ++k) {
        const double scale = (k % 16 == 5) ? 50.0 : 1.0;
        unsigned long long t0, t1;
        for (i = 0; i < SMC_M(NY); ++i) y[i] = (real)(scale * (0.4 * uniform(&s) - 0.2));
        for (i = 0; i < SMC_M(NREF); ++i) ref[i] = (real)(scale * (0.4 * uniform(&s) - 0.2));
        if (k % 64 == 7) y[0] = (real)NAN;
        t0 = ticks();
        SMC(step)(&c, y, ref, u);
        t1 = ticks();
        t[k] = t1 - t0;
        acc += (double)u[0];
    }
    b = ticks();
    w1 = wall();
    report("step", t, steps);
    printf("ticks_per_ns %.6f\n", (double)(b - a) / (w1 - w0));
    fprintf(stderr, "%g\n", acc);
    free(t);
    return 0;
}
