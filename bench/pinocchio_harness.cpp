// Pinocchio C++ timing harness for bench/bench_codegen.py (header-only build, cached in bench/.cache).
//
// Usage: pinocchio_harness MODEL.txt ITERATIONS [check]
// (check: print the first pool state "q ...", "v ...", "tau ..." and, with constraints, constraintDynamics'
// "ddq ..." and "lambda ..." on it, and stop: bench_codegen.py compares them with pinocchio's Python
// bindings on the model it wrote, so the file was read as meant.)
// MODEL.txt, written by bench_codegen.py from a Pinocchio model parsed from a URDF:
//   nj  gx gy gz
//   then per joint: kind ax ay az parent  R(9, row-major) p(3)  mass c(3) I(6: xx xy yy xz yz zz)
// kind: RX RY RZ PX PY PZ RU (revolute, unaligned axis) PU, FF (free-flyer: q = [p; quaternion x y z w],
// nq = 7, nv = 6; its axis is ignored).
// Then "armature" and nv numbers (the rotor inertias on the diagonal of M, model.armature).
// Then optionally "nc mu iterations" and per constraint one line, a rigid constraint (RigidConstraintModel,
// LOCAL_WORLD_ALIGNED):
//   C3 (point) or C6 (pose) joint R(9) p(3): between that placement on the joint and the world (a contact);
//   L3 or L6 joint1 R1(9) p1(3) joint2 R2(9) p2(3): between placements on two joints (a closed loop,
//   both bodies may move).
// With constraints, constraintDynamics is timed too, with ProximalSettings(1e-12, mu, iterations):
// mu = 0 and one iteration is the plain KKT solve; a loop with redundant rows (a planar linkage's
// out-of-plane row) needs mu > 0.
// States: q uniform in [-1, 1] with each free-flyer's quaternion normalised, v, a in [-1, 1].
// Prints "name ns_per_call" for forwardKinematics, computeJointJacobians, crba,
// computeCoriolisMatrix, computeGeneralizedGravity, rnea, aba, computeRNEADerivatives,
// computeABADerivatives, computeMinverse, computeJointTorqueRegressor (bench/bench_identification.py):
// the same loop as the
// generated NAME_bench.c (a pool of 64 fixed pseudo-random states, cycled; the best of 50 timed windows).
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/algorithm/aba-derivatives.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/constrained-dynamics.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

namespace pin = pinocchio;

typedef PINOCCHIO_STD_VECTOR_WITH_EIGEN_ALLOCATOR(pin::RigidConstraintModel) ContactModels;
typedef PINOCCHIO_STD_VECTOR_WITH_EIGEN_ALLOCATOR(pin::RigidConstraintData) ContactDatas;

static pin::Model read_model(const char *path, ContactModels &contacts, double &mu, int &iterations) {
  std::ifstream in(path);
  int nj;
  double gx, gy, gz;
  in >> nj >> gx >> gy >> gz;
  pin::Model model;
  for (int j = 0; j < nj; ++j) {
    std::string kind;
    double ax, ay, az;
    int parent;
    Eigen::Matrix3d R;
    Eigen::Vector3d p, c;
    double m, I[6];
    in >> kind >> ax >> ay >> az >> parent;
    for (int r = 0; r < 3; ++r) for (int k = 0; k < 3; ++k) in >> R(r, k);
    in >> p(0) >> p(1) >> p(2) >> m >> c(0) >> c(1) >> c(2);
    for (int k = 0; k < 6; ++k) in >> I[k];
    pin::SE3 placement(R, p);
    std::string name = "j" + std::to_string(j + 1);
    pin::JointIndex id;
    Eigen::Vector3d axis(ax, ay, az);
    if (kind == "RX") id = model.addJoint(parent, pin::JointModelRX(), placement, name);
    else if (kind == "RY") id = model.addJoint(parent, pin::JointModelRY(), placement, name);
    else if (kind == "RZ") id = model.addJoint(parent, pin::JointModelRZ(), placement, name);
    else if (kind == "PX") id = model.addJoint(parent, pin::JointModelPX(), placement, name);
    else if (kind == "PY") id = model.addJoint(parent, pin::JointModelPY(), placement, name);
    else if (kind == "PZ") id = model.addJoint(parent, pin::JointModelPZ(), placement, name);
    else if (kind == "RU") id = model.addJoint(parent, pin::JointModelRevoluteUnaligned(axis), placement, name);
    else if (kind == "PU") id = model.addJoint(parent, pin::JointModelPrismaticUnaligned(axis), placement, name);
    else if (kind == "FF") id = model.addJoint(parent, pin::JointModelFreeFlyer(), placement, name);
    else { std::cerr << "unknown joint kind " << kind << "\n"; std::exit(2); }
    Eigen::Matrix3d Ic;
    Ic << I[0], I[1], I[3], I[1], I[2], I[4], I[3], I[4], I[5];
    model.appendBodyToJoint(id, pin::Inertia(m, c, Ic), pin::SE3::Identity());
  }
  model.gravity.linear(Eigen::Vector3d(gx, gy, gz));
  std::string word;
  in >> word;
  if (word != "armature") { std::cerr << "expected armature, read " << word << "\n"; std::exit(2); }
  for (int i = 0; i < model.nv; ++i) in >> model.armature(i);
  int nc = 0;
  if (in >> nc >> mu >> iterations) {
    auto placement = [&]() {
      Eigen::Matrix3d R;
      Eigen::Vector3d p;
      for (int r = 0; r < 3; ++r) for (int k = 0; k < 3; ++k) in >> R(r, k);
      in >> p(0) >> p(1) >> p(2);
      return pin::SE3(R, p);
    };
    for (int c = 0; c < nc; ++c) {
      std::string kind;
      int joint;
      in >> kind >> joint;
      pin::SE3 M1 = placement();
      pin::ContactType type = (kind == "C6" || kind == "L6") ? pin::CONTACT_6D : pin::CONTACT_3D;
      if (kind == "C3" || kind == "C6") {
        contacts.push_back(pin::RigidConstraintModel(type, model, (pin::JointIndex)joint, M1, pin::LOCAL_WORLD_ALIGNED));
      } else if (kind == "L3" || kind == "L6") {
        int joint2;
        in >> joint2;
        pin::SE3 M2 = placement();
        contacts.push_back(pin::RigidConstraintModel(type, model, (pin::JointIndex)joint, M1, (pin::JointIndex)joint2, M2,
                                                     pin::LOCAL_WORLD_ALIGNED));
      } else { std::cerr << "unknown constraint kind " << kind << "\n"; std::exit(2); }
    }
  }
  return model;
}

int main(int argc, char **argv) {
  if (argc < 3) { std::cerr << "usage: pinocchio_harness MODEL.txt ITERATIONS\n"; return 2; }
  ContactModels contacts;
  double mu = 0.0;
  int iterations = 1;
  pin::Model model = read_model(argv[1], contacts, mu, iterations);
  long iters = std::atol(argv[2]);
  pin::Data data(model);
  const int POOL = 64, n = model.nv;
  std::vector<Eigen::VectorXd> Q, V, A;
  unsigned long long s = 88172645463325252ULL;
  auto rnd = [&]() { s ^= s << 13; s ^= s >> 7; s ^= s << 17; return ((double)(s >> 11) / 9007199254740992.0) * 2.0 - 1.0; };
  for (int k = 0; k < POOL; ++k) {
    Eigen::VectorXd q(model.nq), v(n), a(n);
    for (int i = 0; i < model.nq; ++i) q(i) = rnd();
    pin::normalize(model, q);                 // unit quaternions of the free-flyers (nothing else changes)
    for (int i = 0; i < n; ++i) v(i) = rnd();
    for (int i = 0; i < n; ++i) a(i) = rnd();
    Q.push_back(q); V.push_back(v); A.push_back(a);
  }
  if (argc > 3 && std::string(argv[3]) == "check") {     // the first pool state and constraintDynamics on it
    auto row = [](const char *name, const Eigen::VectorXd &x) {
      std::printf("%s", name);
      for (int i = 0; i < x.size(); ++i) std::printf(" %.17g", x(i));
      std::printf("\n");
    };
    row("q", Q[0]); row("v", V[0]); row("tau", A[0]);
    if (!contacts.empty()) {
      ContactDatas cdatas;
      for (const auto &cm : contacts) cdatas.push_back(pin::RigidConstraintData(cm));
      pin::initConstraintDynamics(model, data, contacts, cdatas);
      pin::ProximalSettings settings(1e-12, mu, iterations);
      row("ddq", pin::constraintDynamics(model, data, Q[0], V[0], A[0], contacts, cdatas, settings));
      row("lambda", data.lambda_c);
    }
    return 0;
  }
  double sink = 0;
  const long WINDOWS = 50, per = iters / WINDOWS > 0 ? iters / WINDOWS : 1;
  auto time = [&](const char *name, auto &&fn, auto &&read) {   // the best of WINDOWS timed windows
    for (long k = 0; k < 1000; ++k) fn(k % POOL);
    double best = 1e300;
    for (long w = 0; w < WINDOWS; ++w) {
      auto t0 = std::chrono::steady_clock::now();
      for (long k = 0; k < per; ++k) { fn(k % POOL); sink += read(); }
      auto t1 = std::chrono::steady_clock::now();
      best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / (double)per);
    }
    std::printf("%-28s %10.1f\n", name, best);
  };
  time("forwardKinematics", [&](int k) { pin::forwardKinematics(model, data, Q[k]); },
       [&]() { return data.oMi[model.njoints - 1].translation()(0); });
  time("computeJointJacobians", [&](int k) { pin::computeJointJacobians(model, data, Q[k]); },
       [&]() { return data.J(0, n - 1); });
  time("crba", [&](int k) { pin::crba(model, data, Q[k]); }, [&]() { return data.M(0, n - 1); });
  time("computeCoriolisMatrix", [&](int k) { pin::computeCoriolisMatrix(model, data, Q[k], V[k]); },
       [&]() { return data.C(0, n - 1); });
  time("computeGeneralizedGravity", [&](int k) { pin::computeGeneralizedGravity(model, data, Q[k]); },
       [&]() { return data.g(0); });
  time("rnea", [&](int k) { pin::rnea(model, data, Q[k], V[k], A[k]); }, [&]() { return data.tau(0); });
  time("aba", [&](int k) { pin::aba(model, data, Q[k], V[k], A[k]); }, [&]() { return data.ddq(0); });
  // A[k] serves as the torque of the forward-dynamics derivatives (any values do)
  time("computeRNEADerivatives", [&](int k) { pin::computeRNEADerivatives(model, data, Q[k], V[k], A[k]); },
       [&]() { return data.dtau_dq(0, n - 1) + data.dtau_dv(0, n - 1) + data.M(0, n - 1); });
  time("computeABADerivatives", [&](int k) { pin::computeABADerivatives(model, data, Q[k], V[k], A[k]); },
       [&]() { return data.ddq_dq(0, n - 1) + data.ddq_dv(0, n - 1) + data.Minv(0, n - 1); });
  time("computeMinverse", [&](int k) { pin::computeMinverse(model, data, Q[k]); }, [&]() { return data.Minv(0, n - 1); });
  time("computeJointTorqueRegressor", [&](int k) { pin::computeJointTorqueRegressor(model, data, Q[k], V[k], A[k]); },
       [&]() { return data.jointTorqueRegressor(0, 10 * n - 1); });
  if (!contacts.empty()) {
    ContactDatas cdatas;
    for (const auto &cm : contacts) cdatas.push_back(pin::RigidConstraintData(cm));
    pin::initConstraintDynamics(model, data, contacts, cdatas);
    pin::ProximalSettings settings(1e-12, mu, iterations);
    time("constraintDynamics", [&](int k) { pin::constraintDynamics(model, data, Q[k], V[k], A[k], contacts, cdatas, settings); },
         [&]() { return data.ddq(0) + data.lambda_c(0); });
  }
  if (sink == 12345.678) std::printf("%g\n", sink);
  return 0;
}
