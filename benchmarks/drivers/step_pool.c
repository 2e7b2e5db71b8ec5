/* benchmarks/bench_step_rnead.py: SMC(step) over a pool of states, built as a shared object that
 * cpp/step_rnead_timing.cpp loads beside Pinocchio's computeRNEADerivatives, so that both are timed
 * in interleaved rounds of one process.
 *
 * step_pool.h (written by the script, in the -I folder) defines POOL and the states
 * pool_y[POOL][NY], pool_ref[POOL][NREF]: the measured (q, qd, qdd) that Pinocchio gets as
 * (q, v, a), and a reference near each. Compile with -fPIC -shared -fvisibility=hidden: only the
 * two entry points below are exported, so the calls to the step are direct ones inside the object.
 */
#include SMC_HEADER
#include "step_pool.h"

#define EXPORT __attribute__((visibility("default")))

static SMC(ctl_t) ctl;
static volatile double sink;

/* reps steps, state i % POOL, the command's first entry read after each (as Pinocchio's loop
 * reads dtau_dq(0, 0)), so no step can be dropped. */
EXPORT void bench_run(long reps)
{
    long i;
    static int ready;
    SMC(real_t) u[SMC_M(N)];
    if (!ready) {
        SMC(init)(&ctl);
        ready = 1;
    }
    for (i = 0; i < reps; ++i) {
        const int k = (int)(i % POOL);
        SMC(step)(&ctl, pool_y[k], pool_ref[k], u);
        sink = sink + u[0];
    }
}

/* One pass over the pool from a fresh controller: the OR of the status bits, and how many
 * states saturated (status bit 1) in *saturated. The benchmark requires no error bit: every
 * timed step runs the law. */
EXPORT int bench_check(int *saturated)
{
    int k, any = 0;
    SMC(real_t) u[SMC_M(N)];
    SMC(init)(&ctl);
    *saturated = 0;
    for (k = 0; k < POOL; ++k) {
        const int st = SMC(step)(&ctl, pool_y[k], pool_ref[k], u);
        any |= st;
        *saturated += (st & SMC_M(STATUS_SATURATED)) != 0;
    }
    return any;
}

#ifdef STEP_POOL_MAIN
/* The same loop as a program, for callgrind (bench_step_rnead.py --callgrind): argv[1] steps. */
#include <stdlib.h>
int main(int argc, char **argv)
{
    bench_run(argc > 1 ? atol(argv[1]) : 6400L);
    return 0;
}
#endif
