// A Pinocchio model from the small text file that benchmarks/pinocchio_ref.py writes from
// Pinocchio's own URDF parser (the wheel ships neither urdfdom nor model-serialization
// headers): one line per joint,
//   parent type ax ay az  R(9, row-major) t(3)  m c(3) I(6: xx xy xz yy yz zz)
// type: RX..RZ, PX..PZ (axis-aligned), RU, PU (unaligned, axis given), CX..CZ (continuous).
// Gravity is (0, 0, -9.81), as in every robot file of the benchmarks.
#pragma once

#include <fstream>
#include <stdexcept>
#include <string>

#include <pinocchio/multibody.hpp>

inline pinocchio::Model read_model(const char *path) {
  pinocchio::Model model;
  std::ifstream in(path);
  if (!in) throw std::runtime_error(std::string("cannot read ") + path);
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
    const auto p = static_cast<pinocchio::JointIndex>(parent);
    pinocchio::JointIndex id;
    if (type == "RX") id = model.addJoint(p, pinocchio::JointModelRX(), place, name);
    else if (type == "RY") id = model.addJoint(p, pinocchio::JointModelRY(), place, name);
    else if (type == "RZ") id = model.addJoint(p, pinocchio::JointModelRZ(), place, name);
    else if (type == "PX") id = model.addJoint(p, pinocchio::JointModelPX(), place, name);
    else if (type == "PY") id = model.addJoint(p, pinocchio::JointModelPY(), place, name);
    else if (type == "PZ") id = model.addJoint(p, pinocchio::JointModelPZ(), place, name);
    else if (type == "RU") id = model.addJoint(p, pinocchio::JointModelRevoluteUnaligned(axis), place, name);
    else if (type == "CX") id = model.addJoint(p, pinocchio::JointModelRUBX(), place, name);
    else if (type == "CY") id = model.addJoint(p, pinocchio::JointModelRUBY(), place, name);
    else if (type == "CZ") id = model.addJoint(p, pinocchio::JointModelRUBZ(), place, name);
    else if (type == "PU") id = model.addJoint(p, pinocchio::JointModelPrismaticUnaligned(axis), place, name);
    else throw std::runtime_error("unknown joint type " + type);
    Eigen::Matrix3d inertia;
    inertia << I[0], I[1], I[2], I[1], I[3], I[4], I[2], I[4], I[5];
    model.appendBodyToJoint(id, pinocchio::Inertia(m, Eigen::Vector3d(c[0], c[1], c[2]), inertia));
  }
  model.gravity = pinocchio::Motion::Zero();
  model.gravity.linear(Eigen::Vector3d(0, 0, -9.81));
  return model;
}
