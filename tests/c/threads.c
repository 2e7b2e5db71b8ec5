/* Two controllers of one robot, with different parameters and inputs, stepped
 * (1) one after the other, (2) interleaved in one thread, (3) at the same time in two threads;
 * every command and status must be bit-identical across the three. Exit 0 when they are.
 *
 * Usage: threads STEPS. Generic over the robot like fuzz.c (SMC_HEADER, SMC, SMC_M). */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include SMC_HEADER

typedef SMC(real_t) real;
#define N SMC_M(N)
#define NY SMC_M(NY)
#define NREF SMC_M(NREF)

typedef struct {
    SMC(ctl_t) ctl;
    unsigned long long rng;
    long steps;
    real *u;     /* (steps, N) */
    int *status; /* (steps,) */
    int which;
} job_t;

static double uniform(unsigned long long *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return (double)(*s >> 11) * (1.0 / 9007199254740992.0);
}

static void start(job_t *j, int which, long steps)
{
    memset(j, 0, sizeof(*j));
    j->which = which;
    j->steps = steps;
    j->rng = which == 0 ? 0x1234567ULL : 0x89ABCDEFULL;
    j->u = malloc(sizeof(real) * (size_t)(steps * N));
    j->status = malloc(sizeof(int) * (size_t)steps);
    SMC(init)(&j->ctl);
    if (which == 1) { /* other gains, other limits (F: every switching law has it, K not) */
        int i;
        for (i = 0; i < N; ++i) {
            j->ctl.params.F[i] *= (real)2.0;
            j->ctl.params.u_max[i] *= (real)0.5;
        }
        SMC(reset)(&j->ctl);
    }
}

static void one_step(job_t *j, long k)
{
    real y[NY], ref[NREF];
    int i;
    for (i = 0; i < NY; ++i) {
        y[i] = (real)(0.4 * uniform(&j->rng) - 0.2);
    }
    for (i = 0; i < NREF; ++i) {
        ref[i] = (real)(0.4 * uniform(&j->rng) - 0.2);
    }
    if (k % 101 == 7) {
        y[0] = (real)NAN; /* exercise the held-command path too */
    }
    j->status[k] = SMC(step)(&j->ctl, y, ref, j->u + k * N);
}

static void *run(void *arg)
{
    job_t *j = arg;
    long k;
    for (k = 0; k < j->steps; ++k) {
        one_step(j, k);
    }
    return NULL;
}

static int same(const job_t *a, const job_t *b)
{
    return memcmp(a->u, b->u, sizeof(real) * (size_t)(a->steps * N)) == 0
           && memcmp(a->status, b->status, sizeof(int) * (size_t)a->steps) == 0;
}

static void finish(job_t *j)
{
    free(j->u);
    free(j->status);
}

int main(int argc, char **argv)
{
    long steps = argc > 1 ? strtol(argv[1], NULL, 10) : 200000L, k;
    job_t seq[2], mix[2], par[2];
    pthread_t th[2];
    int w, ok = 1, differ;
    for (w = 0; w < 2; ++w) {
        start(&seq[w], w, steps);
        start(&mix[w], w, steps);
        start(&par[w], w, steps);
        run(&seq[w]);
    }
    for (k = 0; k < steps; ++k) {
        one_step(&mix[0], k);
        one_step(&mix[1], k);
    }
    for (w = 0; w < 2; ++w) {
        if (pthread_create(&th[w], NULL, run, &par[w]) != 0) {
            fprintf(stderr, "pthread_create failed\n");
            return 2;
        }
    }
    for (w = 0; w < 2; ++w) {
        pthread_join(th[w], NULL);
    }
    for (w = 0; w < 2; ++w) {
        if (!same(&seq[w], &mix[w])) {
            fprintf(stderr, "controller %d: interleaved stepping differs from stepping alone\n", w);
            ok = 0;
        }
        if (!same(&seq[w], &par[w])) {
            fprintf(stderr, "controller %d: stepping in a thread differs from stepping alone\n", w);
            ok = 0;
        }
    }
    differ = memcmp(seq[0].u, seq[1].u, sizeof(real) * (size_t)(steps * N)) != 0;
    if (!differ) {
        fprintf(stderr, "the two controllers gave the same commands: the test would prove nothing\n");
        ok = 0;
    }
    printf("steps %ld, 2 controllers: sequential == interleaved == threaded: %s\n", steps, ok ? "yes" : "no");
    for (w = 0; w < 2; ++w) {
        finish(&seq[w]);
        finish(&mix[w]);
        finish(&par[w]);
    }
    return ok ? 0 : 1;
}
