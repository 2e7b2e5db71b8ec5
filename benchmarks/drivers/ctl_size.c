/* benchmarks/bench_spine.py: sizeof the controller, for the ctypes baseline's buffer. */
#include <stddef.h>

#include SMC_HEADER

size_t bench_ctl_size(void);

size_t bench_ctl_size(void)
{
    return sizeof(SMC(ctl_t));
}
