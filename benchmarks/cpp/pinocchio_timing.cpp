// Pinocchio's M, C, G on a URDF, timed in compiled C++ (the reference of the UR5 target).
// Built and run by bench_pinocchio.py; prints "crba coriolis gravity total" in nanoseconds.
// The model comes from Pinocchio's own URDF parser in Python, written as a small text file
// by bench_pinocchio.py (the wheel ships neither urdfdom nor model-serialization headers):
// one line per joint: parent type(RX..PZ, RU, PU) ax ay az  R(9, row-major) t(3)  m c(3) I(6).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <fstream>
#include <string>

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
  pinocchio::Model model;
  std::ifstream in(argv[1]);
  int parent;
  std::string type;
  while (in >> parent >> type) {
    double a[3], r[9], t[3], m, c[3], I[6];
    for (double &x : a) in >> x;
    for (double &x : r) in >> x;
    for (double &x : t) in >> x;
    in >> m;
    for (double &x : c) in >> x;
    for (double &x : I) in >> x;
    Eigen::Matrix3d rot;
    rot << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    pinocchio::SE3 place(rot, Eigen::Vector3d(t[0], t[1], t[2]));
    Eigen::Vector3d axis(a[0], a[1], a[2]);
    const std::string name = "j" + std::to_string(model.njoints);
    pinocchio::JointIndex id;
    if (type == "RX") id = model.addJoint(parent, pinocchio::JointModelRX(), place, name);
    else if (type == "RY") id = model.addJoint(parent, pinocchio::JointModelRY(), place, name);
    else if (type == "RZ") id = model.addJoint(parent, pinocchio::JointModelRZ(), place, name);
    else if (type == "PX") id = model.addJoint(parent, pinocchio::JointModelPX(), place, name);
    else if (type == "PY") id = model.addJoint(parent, pinocchio::JointModelPY(), place, name);
    else if (type == "PZ") id = model.addJoint(parent, pinocchio::JointModelPZ(), place, name);
    else if (type == "RU") id = model.addJoint(parent, pinocchio::JointModelRevoluteUnaligned(axis), place, name);
    else if (type == "PU") id = model.addJoint(parent, pinocchio::JointModelPrismaticUnaligned(axis), place, name);
    else { std::fprintf(stderr, "unknown joint type %s\n", type.c_str()); return 2; }
    Eigen::Matrix3d inertia;
    inertia << I[0], I[1], I[2], I[1], I[3], I[4], I[2], I[4], I[5];
    model.appendBodyToJoint(id, pinocchio::Inertia(m, Eigen::Vector3d(c[0], c[1], c[2]), inertia));
  }
  model.gravity = pinocchio::Motion::Zero();
  model.gravity.linear(Eigen::Vector3d(0, 0, -9.81));
  pinocchio::Data data(model);
  // A pool of random states, so the timing is not of one cached point.
  const int pool = 64;
  std::vector<Eigen::VectorXd> qs, vs;
  std::srand(1);
  for (int i = 0; i < pool; ++i) {
    qs.push_back(Eigen::VectorXd::Random(model.nq) * 3.0);
    vs.push_back(Eigen::VectorXd::Random(model.nv));
  }
  volatile double sink = 0;
  double t_crba = best_ns([&](int i) { pinocchio::crba(model, data, qs[i % pool]); sink = sink + data.M(0, 0); }, reps, rounds);
  double t_cor = best_ns([&](int i) {
    pinocchio::computeCoriolisMatrix(model, data, qs[i % pool], vs[i % pool]); sink = sink + data.C(0, 0); }, reps, rounds);
  double t_grav = best_ns([&](int i) {
    pinocchio::computeGeneralizedGravity(model, data, qs[i % pool]); sink = sink + data.g(0); }, reps, rounds);
  std::printf("%.1f %.1f %.1f %.1f\n", t_crba, t_cor, t_grav, t_crba + t_cor + t_grav);
  return 0;
}
