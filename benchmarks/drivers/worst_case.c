/* benchmarks/bench_worst_case.py: the time of every one of `steps` SMC(step) calls, each on fresh
 * pseudo-random inputs (xorshift: y and ref uniform in +-0.2 on most steps; on one step in 16 a
 * wild one: +-10, so the law saturates; on one in 64 a NaN in y, so the command is held), timed
 * one by one with the x86 time-stamp counter (rdtsc, serialised by lfence) or, elsewhere,
 * clock_gettime. Before each step an empty timed region is timed too, so the timer's own cost and
 * the machine's interruptions are sampled in the same run, interleaved with the steps.
 *
 * As much of a real-time set-up as a process can make without root isolation: the memory locked
 * (mlockall) and touched before timing, pinned to CORE (sched_setaffinity), SCHED_FIFO when the
 * system permits it, and a warm-up of WARMUP untimed steps. Each is reported as done or refused.
 *
 * A sample is counted as interrupted when it exceeds its own median by more than FACTOR times the
 * empty region's p99.99: a gap that the timer alone shows almost never, so the core was taken away
 * (an interrupt, a preemption). Such samples are counted and reported, and the quantiles are given
 * both with them and without them; nothing is dropped silently.
 *
 * With PASSES > 1 the whole run (init, warm-up, the same pseudo-random inputs) is repeated, and
 * each step's smallest time over the passes is kept beside its first. Step k of every pass has
 * the same input, the same state and the same steps before it, so every cost that comes from the
 * code and its data is in each pass (branch history and caches included), while an interruption
 * of the machine hits one pass of a step, rarely all of them: the minima's tail is the step's
 * own, the first pass's tail the machine's.
 *
 *   usage: worst_case STEPS CORE WARMUP FACTOR FIFO [PASSES]   (FIFO 0: stay SCHED_OTHER)
 *   stdout, one "key values..." line each: setup lines (mlock, affinity, sched), then
 *   "empty" and "step" (p50 p90 p99 p99.9 p99.99 max, ticks), "threshold" (ticks of excess),
 *   "interrupted_empty" and "interrupted_step" (counts), "step_clean" (the quantiles of the step
 *   without its interrupted samples), "nivcsw" (involuntary context switches during the timed
 *   loop), "ticks_per_ns" (of the first pass); with PASSES > 1 also "empty_min" and "step_min" (the
 *   quantiles of the minima), "pass_mismatch" (passes whose commands differed from the first's:
 *   0 unless a pass was not a repeat) and "top_min" (of the minima at or above their p99.99: how
 *   many were moderate, saturating, NaN steps). */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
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

static const double Q[] = {0.5, 0.9, 0.99, 0.999, 0.9999};

static unsigned long long quantile(const unsigned long long *sorted, long n, double q)
{
    return sorted[(long)(q * (double)(n - 1))];
}

static void report(const char *name, const unsigned long long *sorted, long n)
{
    int k;
    printf("%s", name);
    for (k = 0; k < 5; ++k) {
        printf(" %llu", quantile(sorted, n, Q[k]));
    }
    printf(" %llu\n", sorted[n - 1]);
}

/* Samples of a sorted array above median + excess. */
static long above(const unsigned long long *sorted, long n, unsigned long long excess)
{
    const unsigned long long limit = quantile(sorted, n, 0.5) + excess;
    long k = n;
    while (k > 0 && sorted[k - 1] > limit) {
        --k;
    }
    return n - k;
}

static double wall(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static void setup(int core, int fifo)
{
    struct sched_param sp;
    cpu_set_t set;
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
        printf("mlock yes\n");
    } else {
        printf("mlock no (%s)\n", strerror(errno));
    }
    CPU_ZERO(&set);
    CPU_SET(core, &set);
    if (sched_setaffinity(0, sizeof(set), &set) == 0) {
        printf("affinity %d\n", core);
    } else {
        printf("affinity none (core %d: %s)\n", core, strerror(errno));
    }
    /* One below the maximum: above every normal task and most kernel threads, below the
     * migration/watchdog threads. The timed loop is bounded (a few seconds), which matters where
     * the kernel's RT throttling is off (sched_rt_runtime_us = -1 or = the period): nothing else
     * then runs on this core until it ends. */
    memset(&sp, 0, sizeof(sp));
    sp.sched_priority = sched_get_priority_max(SCHED_FIFO) - 1;
    if (!fifo) {
        printf("sched SCHED_OTHER (SCHED_FIFO not asked for)\n");
    } else if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
        printf("sched SCHED_FIFO %d\n", sp.sched_priority);
    } else {
        printf("sched SCHED_OTHER (SCHED_FIFO refused: %s)\n", strerror(errno));
    }
}

int main(int argc, char **argv)
{
    const long steps = argc > 1 ? strtol(argv[1], NULL, 10) : 1000000L;
    const int core = argc > 2 ? (int)strtol(argv[2], NULL, 10) : 0;
    const long warmup = argc > 3 ? strtol(argv[3], NULL, 10) : 100000L;
    const double factor = argc > 4 ? strtod(argv[4], NULL) : 20.0;
    const int fifo = argc > 5 ? (int)strtol(argv[5], NULL, 10) : 1;
    const int passes = argc > 6 ? (int)strtol(argv[6], NULL, 10) : 1;
    unsigned long long *t, *e, *tm = NULL, *em = NULL, *sorted_tm = NULL, top[3] = {0, 0, 0}, hash = 0, first = 0;
    unsigned long long s, a = 0, b, excess;
    real y[SMC_M(NY)], ref[SMC_M(NREF)], u[SMC_M(N)];
    SMC(ctl_t) c;
    struct rusage r0, r1;
    double acc = 0.0, w0 = 0.0, w1;
    long k, bad_step, bad_empty, mismatch = 0;
    int i, pass;
    if (steps < 1 || passes < 1) {
        fprintf(stderr, "worst_case: STEPS and PASSES must be at least 1\n");
        return 1;
    }
    setup(core, fifo);
    memset(&r0, 0, sizeof(r0));
    t = malloc(sizeof(unsigned long long) * (size_t)steps);
    e = malloc(sizeof(unsigned long long) * (size_t)steps);
    if (passes > 1) {
        tm = malloc(sizeof(unsigned long long) * (size_t)steps);
        em = malloc(sizeof(unsigned long long) * (size_t)steps);
        sorted_tm = malloc(sizeof(unsigned long long) * (size_t)steps);
        if (tm == NULL || em == NULL || sorted_tm == NULL) {
            fprintf(stderr, "worst_case: out of memory\n");
            return 1;
        }
        memset(tm, 0, sizeof(unsigned long long) * (size_t)steps); /* present before timing, as t and e */
        memset(em, 0, sizeof(unsigned long long) * (size_t)steps);
    }
    if (t == NULL || e == NULL) {
        fprintf(stderr, "worst_case: out of memory\n");
        return 1;
    }
    memset(t, 0, sizeof(unsigned long long) * (size_t)steps); /* every page present before timing */
    memset(e, 0, sizeof(unsigned long long) * (size_t)steps);
    for (pass = 0; pass < passes; ++pass) {
        s = 88172645463325252ULL;
        hash = 1469598103934665603ULL;
        SMC(init)(&c);
        for (k = 0; k < warmup + steps; ++k) {
            const double scale = (k % 16 == 5) ? 50.0 : 1.0;
            unsigned long long t0, t1;
            size_t j;
            if (k == warmup && pass == 0) { /* the timed part starts */
                getrusage(RUSAGE_SELF, &r0);
                w0 = wall();
                a = ticks();
            }
            for (i = 0; i < SMC_M(NY); ++i) y[i] = (real)(scale * (0.4 * uniform(&s) - 0.2));
            for (i = 0; i < SMC_M(NREF); ++i) ref[i] = (real)(scale * (0.4 * uniform(&s) - 0.2));
            if (k % 64 == 7) y[0] = (real)NAN;
            t0 = ticks();
            t1 = ticks();
            if (k >= warmup && pass == 0) e[k - warmup] = t1 - t0;
            if (k >= warmup && passes > 1 && (pass == 0 || t1 - t0 < em[k - warmup])) em[k - warmup] = t1 - t0;
            t0 = ticks();
            SMC(step)(&c, y, ref, u);
            t1 = ticks();
            if (k >= warmup && pass == 0) t[k - warmup] = t1 - t0;
            if (k >= warmup && passes > 1 && (pass == 0 || t1 - t0 < tm[k - warmup])) tm[k - warmup] = t1 - t0;
            acc += (double)u[0];
            for (j = 0; passes > 1 && j < sizeof(u); ++j) { /* FNV-1a of the commands: is the pass a repeat? */
                hash = (hash ^ ((const unsigned char *)u)[j]) * 1099511628211ULL;
            }
        }
        if (pass == 0) {
            b = ticks();
            w1 = wall();
            getrusage(RUSAGE_SELF, &r1);
            first = hash;
        } else if (hash != first) {
            ++mismatch;
        }
    }
    qsort(e, (size_t)steps, sizeof(e[0]), cmp);
    qsort(t, (size_t)steps, sizeof(t[0]), cmp);
    report("empty", e, steps);
    report("step", t, steps);
    excess = (unsigned long long)(factor * (double)quantile(e, steps, 0.9999));
    bad_empty = above(e, steps, excess);
    bad_step = above(t, steps, excess);
    printf("threshold %llu\n", excess);
    printf("interrupted_empty %ld\n", bad_empty);
    printf("interrupted_step %ld\n", bad_step);
    if (bad_step < steps) {
        report("step_clean", t, steps - bad_step); /* the sorted prefix below the threshold */
    }
    if (passes > 1) {
        unsigned long long q;
        memcpy(sorted_tm, tm, sizeof(unsigned long long) * (size_t)steps);
        qsort(em, (size_t)steps, sizeof(em[0]), cmp);
        qsort(sorted_tm, (size_t)steps, sizeof(sorted_tm[0]), cmp);
        report("empty_min", em, steps);
        report("step_min", sorted_tm, steps);
        q = quantile(sorted_tm, steps, 0.9999);
        for (k = 0; k < steps; ++k) { /* the input class of step k, as drawn above */
            if (tm[k] >= q) ++top[((k + warmup) % 64 == 7) ? 2 : ((k + warmup) % 16 == 5) ? 1 : 0];
        }
        printf("pass_mismatch %ld\n", mismatch);
        printf("top_min %llu %llu %llu\n", top[0], top[1], top[2]);
        free(tm);
        free(em);
        free(sorted_tm);
    }
    printf("nivcsw %ld\n", r1.ru_nivcsw - r0.ru_nivcsw);
    printf("ticks_per_ns %.6f\n", (double)(b - a) / (w1 - w0));
    fprintf(stderr, "%g\n", acc);
    free(t);
    free(e);
    return 0;
}
