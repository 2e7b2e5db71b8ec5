// Pinocchio's M, C, G on a URDF, timed in compiled C++ (the reference of the UR5 target).
// Built and run by bench_scaling.py; prints "crba coriolis gravity total rnea_derivatives" in
// nanoseconds (the last: computeRNEADerivatives at (q, v, a), the observer's reference in bench_observer.py).
// The model file: see pin_model.hpp.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include "pin_model.hpp"

using Clock = std::chrono::steady_clock;

template <class F>
static double best_ns(F f, int reps, int rounds) {
  double best = 1e300;
  for (int r = 0; r < rounds; ++r) {
    auto t0 = Clock::now();
    for (int i = 0; i < reps; ++i) f(i);
    double ns = std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / reps;
    if (ns < best) best = ns;
  }
  return best;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s MODEL.txt [reps [rounds]]\n", argv[0]);
    return 2;
  }
  // Many short rounds, best kept: the least disturbed round on a busy machine.
  const int reps = argc > 2 ? std::atoi(argv[2]) : 2000;
  const int rounds = argc > 3 ? std::atoi(argv[3]) : 200;
  const pinocchio::Model model = read_model(argv[1]);
  pinocchio::Data data(model);
  // A pool of random states, so the timing is not of one cached point.
  const int pool = 64;
  std::vector<Eigen::VectorXd> qs, vs, as;
  std::srand(1);
  for (int i = 0; i < pool; ++i) {
    qs.push_back(Eigen::VectorXd::Random(model.nq) * 3.0);
    vs.push_back(Eigen::VectorXd::Random(model.nv));
    as.push_back(Eigen::VectorXd::Random(model.nv));
  }
  volatile double sink = 0;
  double t_crba = best_ns([&](int i) { pinocchio::crba(model, data, qs[i % pool]); sink = sink + data.M(0, 0); }, reps, rounds);
  double t_cor = best_ns([&](int i) {
    pinocchio::computeCoriolisMatrix(model, data, qs[i % pool], vs[i % pool]); sink = sink + data.C(0, 0); }, reps, rounds);
  double t_grav = best_ns([&](int i) {
    pinocchio::computeGeneralizedGravity(model, data, qs[i % pool]); sink = sink + data.g(0); }, reps, rounds);
  double t_rnead = best_ns([&](int i) {
    pinocchio::computeRNEADerivatives(model, data, qs[i % pool], vs[i % pool], as[i % pool]);
    sink = sink + data.dtau_dq(0, 0); }, reps, rounds);
  std::printf("%.1f %.1f %.1f %.1f %.1f\n", t_crba, t_cor, t_grav, t_crba + t_cor + t_grav, t_rnead);
  return 0;
}
