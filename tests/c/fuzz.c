/* Fuzz driver of a generated controller: random, extreme (+-1e300; +-1e38 in float builds), NaN
 * and Inf inputs and parameters, checking after every step the contract of the header:
 *   - the command is finite, and within [u_min, u_max] whenever the limits are valid;
 *   - non-finite y or ref sets STATUS_BAD_INPUT, invalid parameters set STATUS_BAD_PARAM, and
 *     then the last command is held (clipped to a joint's limits whenever those are valid, even
 *     with another parameter bad; unchanged on a joint whose limits are invalid);
 *   - with no error bit, u is u_raw clipped to the limits;
 *   - after a bad step, a clean step (default parameters, moderate inputs) has no error bit.
 * With SMC_BATCH defined it also runs the batch simulator (plant + controller), including a
 * run that diverges. Built with sanitizers or run under valgrind by tests/test_c_safety.py.
 *
 * Usage: fuzz STEPS SEED. Prints the counts of each status bit; exit 0 when every check held.
 * Generic over the robot: -DSMC_HEADER="leg.h" -D'SMC(x)=leg_##x' -D'SMC_M(x)=LEG_##x'. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include SMC_HEADER
#ifdef SMC_BATCH
#include SMC_BATCH
#endif

typedef SMC(real_t) real;
typedef SMC(params_t) params_t;
#define N SMC_M(N)
#define NY SMC_M(NY)
#define NREF SMC_M(NREF)
#define NP SMC_M(NP)

static unsigned long long rng = 88172645463325252ULL;

static unsigned long long next(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

static double uniform(void) /* [0, 1) */
{
    return (double)(next() >> 11) * (1.0 / 9007199254740992.0);
}

/* A double to the real type without undefined behaviour (out of range -> +-inf). */
static real to_real(double v)
{
    if (sizeof(real) < sizeof(double) && isfinite(v) && fabs(v) > (double)FLT_MAX) {
        return (real)(v > 0.0 ? INFINITY : -INFINITY);
    }
    return (real)v;
}

static double moderate(void)
{
    return 2.0 * uniform() - 1.0;
}

/* The extreme finite magnitude of the real type: 1e300 (double) or 1e38 (float). */
#define HUGE_REAL (sizeof(real) < sizeof(double) ? 1e38 : 1e300)
#define EXP_REAL (sizeof(real) < sizeof(double) ? 38.0 : 300.0)

/* Mostly ordinary values, sometimes extreme or non-finite ones. */
static double wild(void)
{
    switch (next() % 16) {
    case 0:
        return (double)NAN;
    case 1:
        return (double)INFINITY;
    case 2:
        return -(double)INFINITY;
    case 3:
        return HUGE_REAL;
    case 4:
        return -HUGE_REAL;
    case 5:
        return 1.0 / HUGE_REAL;
    case 6:
        return pow(10.0, EXP_REAL * (2.0 * uniform() - 1.0)) * (uniform() < 0.5 ? -1.0 : 1.0);
    case 7:
        return 0.0;
    default:
        return moderate() * pow(10.0, floor(4.0 * uniform()));
    }
}

static int finite_all(const real *v, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

static long failures = 0;

static void fail(long k, const char *what, int status)
{
    if (failures < 20) {
        fprintf(stderr, "step %ld: %s (status %d)\n", k, what, status);
    }
    ++failures;
}

/* Perturb one parameter (or the limits) of p. */
static void perturb(params_t *p)
{
    real *flat = (real *)(void *)p; /* the header guarantees NP contiguous reals */
    int i = (int)(next() % N);
    switch (next() % 6) {
    case 0: /* inverted limits */
        p->u_min[i] = to_real(fabs(wild()) + 1.0);
        p->u_max[i] = -p->u_min[i];
        break;
    case 1: /* infinite (valid) or NaN (invalid) limits */
        p->u_min[i] = (real)(uniform() < 0.5 ? -INFINITY : NAN);
        p->u_max[i] = (real)INFINITY;
        break;
    case 2: /* extreme finite gain or model parameter: overflow in the law */
        flat[next() % NP] = to_real(uniform() < 0.5 ? HUGE_REAL : -HUGE_REAL);
        break;
    default: /* anything at any place */
        flat[next() % NP] = to_real(wild());
        break;
    }
}

static real clip(real v, real lo, real hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

static int limits_valid(const params_t *p, int i)
{
    const real lo = p->u_min[i], hi = p->u_max[i];
    return lo <= hi && (isfinite(lo) || lo < 0) && (isfinite(hi) || hi > 0);
}

static void check_step(long k, const SMC(ctl_t) * c, const real held[], const real u[], int status,
                       int inputs_finite)
{
    int i;
    const int params_ok = SMC(params_check)(&c->params);
    if (!finite_all(u, N)) {
        fail(k, "non-finite command", status);
    }
    /* 16, ESTIMATE_CLAMPED, the highest bit, is set (and defined) by observer builds only */
    if (status < 0 || status > 31) {
        fail(k, "status out of range", status);
    }
    if (!inputs_finite != !!(status & SMC_M(STATUS_BAD_INPUT))) {
        fail(k, "BAD_INPUT does not match the inputs", status);
    }
    if (!params_ok != !!(status & SMC_M(STATUS_BAD_PARAM))) {
        fail(k, "BAD_PARAM does not match params_check", status);
    }
    for (i = 0; i < N; ++i) {
        if (params_ok != 0 && !limits_valid(&c->params, i)) {
            fail(k, "params_check accepted invalid limits", status);
        }
        if (u[i] != c->u[i]) {
            fail(k, "returned command differs from ctl.u", status);
        }
        if ((status & SMC_M(STATUS_BAD_PARAM)) && !limits_valid(&c->params, i)) {
            if (u[i] != held[i]) {
                fail(k, "bad parameters: the command was not held", status);
            }
            continue;
        }
        if (!(u[i] >= c->params.u_min[i] && u[i] <= c->params.u_max[i])) {
            fail(k, "command outside valid limits", status);
        }
        if (status & SMC_M(STATUS_ERROR_MASK)) {
            if (u[i] != clip(held[i], c->params.u_min[i], c->params.u_max[i])) {
                fail(k, "error: the command held is not the last one, clipped", status);
            }
        } else if (u[i] != clip(c->u_raw[i], c->params.u_min[i], c->params.u_max[i])) {
            fail(k, "command is not u_raw clipped", status);
        }
    }
}

#ifdef SMC_BATCH
/* Two runs of the closed loop (the second with a diverging plant), through the batch API. */
static void batch_check(void)
{
    enum { R = 3, S = 300 };
    SMC(batch_t) b;
    SMC(ctl_t) c;
    double *params = malloc(sizeof(double) * R * NP), *plant = malloc(sizeof(double) * R * SMC_M(PLANT_NP));
    double *q0 = calloc(R * N, sizeof(double)), *ref = calloc(S * NREF, sizeof(double));
    double *q = malloc(sizeof(double) * R * S * N), *u = malloc(sizeof(double) * R * S * N);
    double *x = malloc(sizeof(double) * R * S * SMC_M(PLANT_NX)), *y = malloc(sizeof(double) * R * S * NY);
    double *ur = malloc(sizeof(double) * R * S * N), *s = malloc(sizeof(double) * R * S * N);
    int *st = malloc(sizeof(int) * R * S);
    long failed[R], k;
    int r, i;
    SMC(init)(&c);
    for (r = 0; r < R; ++r) {
        for (i = 0; i < NP; ++i) {
            params[r * NP + i] = (double)((real *)(void *)&c.params)[i];
        }
        SMC(plant_params_default)(plant + r * SMC_M(PLANT_NP));
    }
    for (k = 0; k < S; ++k) {
        ref[k * NREF] = 0.2 * sin(3.14159 * 1e-3 * (double)k);
    }
    q0[N] = 0.3;                                       /* run 1 starts elsewhere */
    for (i = 0; i < N; ++i) { /* run 2: strongly negative friction, the plant diverges */
        plant[2 * SMC_M(PLANT_NP) + SMC_M(PLANT_VISCOUS) + i] = -1e6;
    }
    memset(&b, 0, sizeof(b));
    b.n_samples = S;
    b.substeps = 2;
    b.enforce_limits = 1;
    b.sample_time = 1e-3;
    b.params = params;
    b.plant = plant;
    b.q0 = q0;
    b.ref = ref;
    b.q = q;
    b.u = u;
    b.x = x;
    b.y = y;
    b.u_raw = ur;
    b.s = s;
    b.status = st;
    b.failed_at = failed;
    SMC(batch_run)(&b, 0, R);
    if (failed[2] < 1) {
        fail(2, "batch: the diverging run was not reported, or failed at once", (int)failed[2]);
    }
    for (k = failed[2] < 0 ? S : failed[2]; k < S; ++k) {
        if (!isnan(q[2 * S * N + k * N]) || st[2 * S + k] != -1) {
            fail(2, "batch: samples after the failure are not blanked", 0);
            break;
        }
    }
    for (r = 0; r < 2; ++r) {
        if (failed[r] != -1) {
            fail(r, "batch: an ordinary run failed", 0);
        }
        for (k = 0; k < S * N; ++k) {
            if (!isfinite(q[r * S * N + k]) || !isfinite(u[r * S * N + k])) {
                fail(r, "batch: non-finite output of an ordinary run", 0);
                break;
            }
        }
    }
    printf("batch: failed_at %ld %ld %ld\n", failed[0], failed[1], failed[2]);
    free(params);
    free(plant);
    free(q0);
    free(ref);
    free(q);
    free(u);
    free(x);
    free(y);
    free(ur);
    free(s);
    free(st);
}
#endif

int main(int argc, char **argv)
{
    long steps = argc > 1 ? strtol(argv[1], NULL, 10) : 100000L, k, counts[5] = {0, 0, 0, 0, 0};
    SMC(ctl_t) c;
    real y[NY], ref[NREF], u[N], held[N];
    int i, status, bad = 0;
    rng ^= (unsigned long long)(argc > 2 ? strtoul(argv[2], NULL, 10) : 1UL) * 0x9E3779B97F4A7C15ULL;
    SMC(init)(&c);
    for (k = 0; k < steps; ++k) {
        int finite_in;
        const int clean = bad && next() % 2 == 0; /* recovery check after a bad step */
        const double mode = uniform();
        if (clean) {
            SMC(params_default)(&c.params);
        } else if (mode < 0.02) {
            perturb(&c.params);
        } else if (mode < 0.04) {
            SMC(params_default)(&c.params);
        }
        for (i = 0; i < NY; ++i) {
            /* A share of near-rest states: on a 6-joint arm almost every moderate random
             * state saturates some joint, and the unsaturated path must be exercised too. */
            y[i] = to_real(mode < 0.1 ? 1e-3 * moderate() : clean || mode < 0.5 ? 0.5 * moderate() : wild());
        }
        for (i = 0; i < NREF; ++i) {
            ref[i] = to_real(mode < 0.1 ? 1e-3 * moderate()
                             : clean || mode < 0.5 ? 0.5 * moderate() : (uniform() < 0.1 ? wild() : moderate()));
        }
        finite_in = finite_all(y, NY) && finite_all(ref, NREF);
        memcpy(held, c.u, sizeof(held));
        status = SMC(step)(&c, y, ref, u);
        check_step(k, &c, held, u, status, finite_in);
        if (clean && (status & SMC_M(STATUS_ERROR_MASK))) {
            fail(k, "no recovery on a clean step", status);
        }
        bad = (status & SMC_M(STATUS_ERROR_MASK)) != 0;
        counts[0] += status == 0;
        for (i = 0; i < 4; ++i) {
            counts[i + 1] += (status >> i) & 1;
        }
        if (k % 997 == 0) {
            SMC(reset)(&c);
            if (!finite_all(c.u, N)) {
                fail(k, "reset gave a non-finite held command", 0);
            }
        }
    }
#ifdef SMC_BATCH
    batch_check();
#endif
    printf("steps %ld ok %ld saturated %ld bad_input %ld numeric %ld bad_param %ld failures %ld\n", steps,
           counts[0], counts[1], counts[2], counts[3], counts[4], failures);
    return failures == 0 ? 0 : 1;
}
