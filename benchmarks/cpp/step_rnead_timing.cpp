// Pinocchio's computeRNEADerivatives against smcgen controller steps, interleaved in one process
// (benchmarks/bench_step_rnead.py).
//
// Usage: step_rnead_timing MODEL.txt POOL.txt REPS ROUNDS [STEP.so ...]
// MODEL.txt: see pin_model.hpp. POOL.txt: "P nq nv", then P lines "q(nq) v(nv) a(nv)" in
// Pinocchio's order, the same states (joint by joint) that the step objects hold as (y, ref).
// Each STEP.so (benchmarks/drivers/step_pool.c linked with a generated core) exports
// `void bench_run(long reps)`, which runs its robot's step `reps` times over its pool.
// Every round times REPS calls of each function, the order rotated round by round so that no
// function always runs after the same one; prints one line per function: its label (rnead, then
// the objects' paths) and its ns per call in every round.
#include <dlfcn.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include "pin_model.hpp"

using Clock = std::chrono::steady_clock;

int main(int argc, char **argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s MODEL.txt POOL.txt REPS ROUNDS [STEP.so ...]\n", argv[0]);
    return 2;
  }
  const pinocchio::Model model = read_model(argv[1]);
  pinocchio::Data data(model);
  const long reps = std::atol(argv[3]);
  const int rounds = std::atoi(argv[4]);
  std::ifstream in(argv[2]);
  int pool = 0, nq = 0, nv = 0;
  in >> pool >> nq >> nv;
  if (!in || nq != model.nq || nv != model.nv) throw std::runtime_error("pool does not match the model");
  std::vector<Eigen::VectorXd> qs(pool, Eigen::VectorXd(nq)), vs(pool, Eigen::VectorXd(nv)), as(pool, Eigen::VectorXd(nv));
  for (int i = 0; i < pool; ++i) {
    for (int k = 0; k < nq; ++k) in >> qs[i][k];
    for (int k = 0; k < nv; ++k) in >> vs[i][k];
    for (int k = 0; k < nv; ++k) in >> as[i][k];
  }
  if (!in) throw std::runtime_error("pool file too short");

  volatile double sink = 0;
  std::vector<std::string> labels{"rnead"};
  std::vector<std::function<void()>> runs;
  // The same loop shape as the step objects' bench_run: state i % pool, the output read once per call.
  runs.push_back([&] {
    for (long i = 0; i < reps; ++i) {
      const int k = static_cast<int>(i % pool);
      pinocchio::computeRNEADerivatives(model, data, qs[k], vs[k], as[k]);
      sink = sink + data.dtau_dq(0, 0);
    }
  });
  for (int a = 5; a < argc; ++a) {
    void *lib = dlopen(argv[a], RTLD_NOW | RTLD_LOCAL);
    if (!lib) throw std::runtime_error(dlerror());
    auto run = reinterpret_cast<void (*)(long)>(dlsym(lib, "bench_run"));
    if (!run) throw std::runtime_error(std::string("no bench_run in ") + argv[a]);
    labels.push_back(argv[a]);
    runs.push_back([run, reps] { run(reps); });
  }
  const int nfun = static_cast<int>(runs.size());
  for (auto &f : runs) f();  // warm up: caches, branch predictors, lazy binding
  std::vector<std::vector<double>> t(nfun, std::vector<double>(rounds));
  for (int r = 0; r < rounds; ++r)
    for (int k = 0; k < nfun; ++k) {
      const int f = (k + r) % nfun;
      const auto t0 = Clock::now();
      runs[f]();
      t[f][r] = std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / static_cast<double>(reps);
    }
  for (int f = 0; f < nfun; ++f) {
    std::printf("%s", labels[f].c_str());
    for (double x : t[f]) std::printf("\t%.3f", x);
    std::printf("\n");
  }
  return 0;
}
