// Pinocchio's side of benches/compare_pinocchio.sh.
//
//   pin_timer check MODEL INPUTS POE_VALUES   compare with poe's results; exit 1 on disagreement
//   pin_timer time  MODEL INPUTS MS           print "<op> <ns per call>" for each op
//   pin_timer count MODEL INPUTS OP N         N calls of OP (for callgrind instruction counts)
//
// MODEL is a joint tree in the plain-text format written by benches/pin_dump_urdf.py (from
// Pinocchio's own URDF parser) or by `poe_timer dump` (from poe's numbers):
//   pinmodel 1
//   joint <RX|RY|RZ|RU|PX|PY|PZ|PU> ax ay az parent R(9, row-major) p(3) mass lever(3) Ic(9)
//   frame <name> parent_joint R(9) p(3)
// The model is rebuilt here with Model::addJoint / appendBodyToJoint / addFrame, so that this
// translation unit instantiates every Pinocchio template itself with our flags (-O3
// -march=native) and never hands an Eigen object to a library compiled with other alignment
// settings.
//
// Timing loop: identical to poe_timer's (src/bin/poe_timer.rs): batch size doubled until a batch
// takes >= MS/BATCHES ms, BATCHES batches timed, median ns per call; inputs cycled. Each call is
// out of line, as in Pinocchio's own benchmark/timings.cpp (PINOCCHIO_DONT_INLINE).

#include "pinocchio/multibody.hpp"
#include "pinocchio/algorithm/aba.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/kinematics.hpp"
#include "pinocchio/algorithm/rnea.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

using namespace pinocchio;

namespace {

const int BATCHES = 21;

struct Inputs {
  int n = 0;
  std::vector<Eigen::VectorXd> q, v, a, tau;  // check set first, then the timing set
  int n_check = 0, n_time = 0;
};

[[noreturn]] void die(const std::string & msg) {
  std::cerr << "pin_timer: " << msg << std::endl;
  std::exit(2);
}

SE3 read_se3(std::istream & in) {
  Eigen::Matrix3d r;
  Eigen::Vector3d p;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) in >> r(i, j);
  in >> p[0] >> p[1] >> p[2];
  return SE3(r, p);
}

Model read_model(const std::string & path, FrameIndex & tool) {
  std::ifstream in(path);
  if (!in) die("cannot open " + path);
  std::string tag;
  int version;
  in >> tag >> version;
  if (tag != "pinmodel" || version != 1) die(path + ": not a pinmodel 1 file");
  Model model;
  bool have_tool = false;
  int k = 0;
  while (in >> tag) {
    if (tag == "joint") {
      std::string ty;
      Eigen::Vector3d axis;
      int parent;
      in >> ty >> axis[0] >> axis[1] >> axis[2] >> parent;
      SE3 placement = read_se3(in);
      double mass;
      Eigen::Vector3d lever;
      Eigen::Matrix3d ic;
      in >> mass >> lever[0] >> lever[1] >> lever[2];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) in >> ic(i, j);
      if (!in) die(path + ": bad joint line");
      const std::string name = "j" + std::to_string(++k);
      JointIndex id;
      if (ty == "RX") id = model.addJoint(parent, JointModelRX(), placement, name);
      else if (ty == "RY") id = model.addJoint(parent, JointModelRY(), placement, name);
      else if (ty == "RZ") id = model.addJoint(parent, JointModelRZ(), placement, name);
      else if (ty == "RU")
        id = model.addJoint(parent, JointModelRevoluteUnaligned(axis), placement, name);
      else if (ty == "PX") id = model.addJoint(parent, JointModelPX(), placement, name);
      else if (ty == "PY") id = model.addJoint(parent, JointModelPY(), placement, name);
      else if (ty == "PZ") id = model.addJoint(parent, JointModelPZ(), placement, name);
      else if (ty == "PU")
        id = model.addJoint(parent, JointModelPrismaticUnaligned(axis), placement, name);
      else die(path + ": unsupported joint type " + ty);
      model.appendBodyToJoint(id, Inertia(mass, lever, Symmetric3(ic)), SE3::Identity());
    } else if (tag == "frame") {
      std::string name;
      int parent;
      in >> name >> parent;
      SE3 placement = read_se3(in);
      if (!in) die(path + ": bad frame line");
      tool = model.addFrame(Frame(name, JointIndex(parent), placement, OP_FRAME));
      have_tool = true;
    } else {
      die(path + ": unknown record " + tag);
    }
  }
  if (!have_tool) die(path + ": no tool frame");
  return model;
}

Inputs read_inputs(const std::string & path) {
  std::ifstream in(path);
  if (!in) die("cannot open " + path);
  std::string tag;
  Inputs x;
  in >> tag >> x.n >> x.n_check >> x.n_time;
  if (tag != "inputs") die(path + ": not an inputs file");
  for (int s = 0; s < x.n_check + x.n_time; ++s) {
    Eigen::VectorXd q(x.n), v(x.n), a(x.n), t(x.n);
    for (auto * vec : {&q, &v, &a, &t})
      for (int i = 0; i < x.n; ++i) in >> (*vec)[i];
    if (!in) die(path + ": short file");
    x.q.push_back(q);
    x.v.push_back(v);
    x.a.push_back(a);
    x.tau.push_back(t);
  }
  return x;
}

// ---- the timed calls ----------------------------------------------------------------------
PINOCCHIO_DONT_INLINE void call_fk(const Model & m, Data & d, const Eigen::VectorXd & q,
                                   FrameIndex tool) {
  forwardKinematics(m, d, q);
  updateFramePlacement(m, d, tool);
}
PINOCCHIO_DONT_INLINE void call_jacobian(const Model & m, Data & d, const Eigen::VectorXd & q,
                                         FrameIndex tool, Data::Matrix6x & J) {
  computeFrameJacobian(m, d, q, tool, WORLD, J);
}
PINOCCHIO_DONT_INLINE void call_jacobian_body(const Model & m, Data & d,
                                              const Eigen::VectorXd & q, FrameIndex tool,
                                              Data::Matrix6x & J) {
  computeFrameJacobian(m, d, q, tool, LOCAL, J);
}
PINOCCHIO_DONT_INLINE void call_rnea(const Model & m, Data & d, const Eigen::VectorXd & q,
                                     const Eigen::VectorXd & v, const Eigen::VectorXd & a) {
  rnea(m, d, q, v, a);
}
PINOCCHIO_DONT_INLINE void call_crba(const Model & m, Data & d, const Eigen::VectorXd & q) {
  crba(m, d, q);
}
PINOCCHIO_DONT_INLINE void call_aba(const Model & m, Data & d, const Eigen::VectorXd & q,
                                    const Eigen::VectorXd & v, const Eigen::VectorXd & tau) {
  aba(m, d, q, v, tau);
}

template<typename F>
double measure(double target_ms, int n_inputs, F f) {
  int k = 0;
  auto batch = [&](long count) {
    auto start = std::chrono::steady_clock::now();
    for (long i = 0; i < count; ++i) {
      f(k);
      if (++k == n_inputs) k = 0;
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const double per_batch = target_ms * 1e-3 / BATCHES;
  long count = 16;
  while (batch(count) < per_batch && count < (1L << 30)) count *= 2;
  std::vector<double> ns(BATCHES);
  for (int b = 0; b < BATCHES; ++b) ns[b] = batch(count) * 1e9 / double(count);
  std::sort(ns.begin(), ns.end());
  return ns[BATCHES / 2];
}

// `count OP N`: N calls of OP, inputs cycled, for valgrind --tool=callgrind with
// --toggle-collect='*call_OP*' (benches/count_instructions.sh): instructions per call.
int count_op(const Model & model, FrameIndex tool, const Inputs & x, const std::string & o, long n) {
  Data data(model);
  Data::Matrix6x J = Data::Matrix6x::Zero(6, model.nv);
  const int off = x.n_check, nt = x.n_time;
  for (long i = 0; i < n; ++i) {
    const int k = off + int(i % nt);
    if (o == "fk") call_fk(model, data, x.q[k], tool);
    else if (o == "jacobian") call_jacobian(model, data, x.q[k], tool, J);
    else if (o == "jacobian_body") call_jacobian_body(model, data, x.q[k], tool, J);
    else if (o == "rnea") call_rnea(model, data, x.q[k], x.v[k], x.a[k]);
    else if (o == "crba") call_crba(model, data, x.q[k]);
    else if (o == "aba") call_aba(model, data, x.q[k], x.v[k], x.tau[k]);
    else die("unknown op " + o);
  }
  return 0;
}

int time_ops(const Model & model, FrameIndex tool, const Inputs & x, double ms) {
  Data data(model);
  Data::Matrix6x J = Data::Matrix6x::Zero(6, model.nv);
  const int off = x.n_check, nt = x.n_time;
  const char * ops[] = {"fk", "jacobian", "rnea", "crba", "aba", "jacobian_body"};
  for (const char * op : ops) {
    const std::string o(op);
    double ns = 0;
    if (o == "fk") ns = measure(ms, nt, [&](int k) { call_fk(model, data, x.q[off + k], tool); });
    else if (o == "jacobian")
      ns = measure(ms, nt, [&](int k) { call_jacobian(model, data, x.q[off + k], tool, J); });
    else if (o == "jacobian_body")
      ns = measure(ms, nt, [&](int k) { call_jacobian_body(model, data, x.q[off + k], tool, J); });
    else if (o == "rnea")
      ns = measure(ms, nt, [&](int k) {
        call_rnea(model, data, x.q[off + k], x.v[off + k], x.a[off + k]);
      });
    else if (o == "crba")
      ns = measure(ms, nt, [&](int k) { call_crba(model, data, x.q[off + k]); });
    else if (o == "aba")
      ns = measure(ms, nt, [&](int k) {
        call_aba(model, data, x.q[off + k], x.v[off + k], x.tau[off + k]);
      });
    std::printf("%s %.2f\n", op, ns);
  }
  return 0;
}

struct Diff {
  const char * what;
  double max_abs = 0, max_rel = 0, worst_poe = 0, worst_pin = 0;
  int worst_state = -1, worst_index = -1;
  void add(int s, int i, double poe, double pin) {
    double d = std::abs(poe - pin);
    if (std::isnan(d)) d = INFINITY;
    const double r = d / std::max(1.0, std::abs(pin));
    max_abs = std::max(max_abs, d);
    if (worst_state < 0 || r > max_rel) {
      max_rel = r;
      worst_poe = poe;
      worst_pin = pin;
      worst_state = s;
      worst_index = i;
    }
  }
};

int check(const Model & model, FrameIndex tool, const Inputs & x, const std::string & values) {
  std::ifstream in(values);
  if (!in) die("cannot open " + values);
  std::string tag;
  int n, ns;
  in >> tag >> n >> ns;
  if (tag != "values" || n != x.n || n != model.nv || ns != x.n_check)
    die(values + ": sizes differ from the model/inputs (nv = " + std::to_string(model.nv) + ")");
  Data data(model);
  Data::Matrix6x J = Data::Matrix6x::Zero(6, n);
  Diff fk{"fk"}, js{"jacobian_space"}, jb{"jacobian_body"}, tau{"rnea"}, mm{"crba"}, fd{"aba"};
  auto read = [&](double & v) {
    in >> v;
    if (!in) die(values + ": short file");
    return v;
  };
  double v;
  for (int s = 0; s < ns; ++s) {
    const Eigen::VectorXd &q = x.q[s], &qd = x.v[s], &qdd = x.a[s], &t = x.tau[s];
    forwardKinematics(model, data, q);
    updateFramePlacement(model, data, tool);
    const SE3 & T = data.oMf[tool];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) fk.add(s, 3 * i + j, read(v), T.rotation()(i, j));
    for (int i = 0; i < 3; ++i) fk.add(s, 9 + i, read(v), T.translation()[i]);
    // Pinocchio's rows are (v, ω); poe's are (ω, v): poe row r is Pinocchio row (r + 3) % 6.
    for (Diff * dj : {&js, &jb}) {
      J.setZero();
      computeFrameJacobian(model, data, q, tool, dj == &js ? WORLD : LOCAL, J);
      for (int r = 0; r < 6; ++r)
        for (int c = 0; c < n; ++c) dj->add(s, r * n + c, read(v), J((r + 3) % 6, c));
    }
    rnea(model, data, q, qd, qdd);
    for (int i = 0; i < n; ++i) tau.add(s, i, read(v), data.tau[i]);
    crba(model, data, q);
    data.M.triangularView<Eigen::StrictlyLower>() =
      data.M.transpose().triangularView<Eigen::StrictlyLower>();
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c) mm.add(s, r * n + c, read(v), data.M(r, c));
    aba(model, data, q, qd, t);
    for (int i = 0; i < n; ++i) fd.add(s, i, read(v), data.ddq[i]);
  }
  const double tol = 1e-9;
  int bad = 0;
  for (const Diff * d : {&fk, &js, &jb, &tau, &mm, &fd}) {
    const bool ok = d->max_rel <= tol;
    bad += !ok;
    std::printf(
      "check %-15s max|poe-pin| %.3e  max rel %.3e  %s (worst: state %d entry %d poe %.15g pin "
      "%.15g)\n",
      d->what, d->max_abs, d->max_rel, ok ? "ok" : "DISAGREE", d->worst_state, d->worst_index,
      d->worst_poe, d->worst_pin);
  }
  return bad ? 1 : 0;
}

}  // namespace

int main(int argc, char ** argv) {
  if (argc != 5 && !(argc == 6 && std::string(argv[1]) == "count")) {
    std::cerr << "usage: pin_timer check MODEL INPUTS POE_VALUES | time MODEL INPUTS MS | count "
                 "MODEL INPUTS OP N\n";
    return 2;
  }
  const std::string mode = argv[1];
  FrameIndex tool = 0;
  const Model model = read_model(argv[2], tool);
  const Inputs x = read_inputs(argv[3]);
  if (x.n != model.nv || model.nq != model.nv)
    die("inputs have " + std::to_string(x.n) + " joints, the model nq = " +
        std::to_string(model.nq) + ", nv = " + std::to_string(model.nv));
  if (mode == "check") return check(model, tool, x, argv[4]);
  if (mode == "time") return time_ops(model, tool, x, std::atof(argv[4]));
  if (mode == "count") return count_op(model, tool, x, argv[4], std::atol(argv[5]));
  die("unknown mode " + mode);
}
