// ffplan._core: pybind11 bindings of the ffplan C++ core (Papadopoulos & Nanos, "On Configuration
// Planning for Free-floating Space Robots"). The physics lives in the C++ headers only; this file
// converts numpy arrays to fixed-size Eigen vectors and back, loops over rows (vectorised calls),
// and turns core Status codes into Python exceptions. Radians and seconds throughout.
//
// Layout (one section per core header, so new bindings slot in next to their header):
//   1. errors       (status.hpp)      ErrorCode, FfplanError, PlanningError
//   2. array helpers                  shape / dtype checks naming the argument
//   3. params       (params.hpp)      SystemParams
//   4. dynamics     (dynamics.hpp)    pfaffian, angular_momentum, d_terms, reduced_inertia, ...
//   5. transform    (transform.hpp, general_transform.hpp)  cm_coefficients, transform_forward,
//                                     transform_inverse (r0 = 0: Eqs. 25-26; r0 > 0: the corrected Eq. 19)
//   6. planner      (planner.hpp, general_planner.hpp)  Plan, GeneralPlan, Peaks, Trajectory, plan
//   7. verify       (verify.hpp)      AttitudeCheck, verify_attitude (Plan or GeneralPlan)
//   8. reachability (reachability.hpp, general_planner.hpp)  ActiveConstraint, Interval, ReachEnd,
//                                       Reachability, AffineH, GeneralLimit, GeneralB4Interval,
//                                       GeneralReachInterval, GeneralReachability, affine_h, b4_interval,
//                                       reachable_attitudes, max_margin_b4, max_margin_shape
//   9. simulate     (simulate.hpp)    Simulation, simulate (Plan or GeneralPlan)
// Functions that exist for both mounts dispatch on r0 (r0 = 0: the CM-mount code of the paper's Section
// III.B; r0 > 0: the general-mount code of docs/general_mount.md).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <ffplan/ffplan.hpp>
#include <ffplan/reachability.hpp>
#include <ffplan/simulate.hpp>
#include <ffplan/verify.hpp>

#include "bind_limits.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace {

using Params = ffplan::SystemParams<double>;
using PlanD = ffplan::Plan<double>;
using V2 = ffplan::Vector2<double>;
using V3 = ffplan::Vector3<double>;
using M2 = ffplan::Matrix2<double>;
using ffplan::ErrorCode;

// ---------------------------------------------------------------------------------------------
// 1. errors (status.hpp)
// ---------------------------------------------------------------------------------------------
// Module-lifetime objects; deliberately never released (the module is never unloaded).
PyObject* g_error_code_enum = nullptr;  // ffplan.ErrorCode (enum.StrEnum)
PyObject* g_ffplan_error = nullptr;     // ffplan.FfplanError(ValueError)
PyObject* g_planning_error = nullptr;   // ffplan.PlanningError(FfplanError)

py::object error_code_member(ErrorCode c) {
  return py::reinterpret_borrow<py::object>(g_error_code_enum).attr(ffplan::to_string(c));
}

// Raises `type` (FfplanError or PlanningError) with message `msg` and attribute .code.
[[noreturn]] void raise_core(PyObject* type, ErrorCode code, const std::string& msg) {
  py::object exc = py::reinterpret_borrow<py::object>(type)(msg);
  exc.attr("code") = error_code_member(code);
  PyErr_SetObject(type, exc.ptr());
  throw py::error_already_set();
}

void check(const ffplan::Status& st) {
  if (!st) raise_core(g_ffplan_error, st.code, st.message);
}

template <class T>
const T& value_or_raise(const ffplan::Result<T>& r) {
  if (!r) raise_core(g_ffplan_error, r.code(), r.message());
  return r.value;
}

// ---------------------------------------------------------------------------------------------
// 2. array helpers: numpy in, numpy out; inputs of shape (k,) or (N, k)
// ---------------------------------------------------------------------------------------------
using DArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

std::string shape_str(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i) s += ", ";
    s += std::to_string(a.shape(i));
  }
  if (a.ndim() == 1) s += ",";
  return s + ")";
}

// Any real-number array-like as a C-contiguous float64 array; ValueError naming `name` otherwise.
DArray as_float_array(py::handle obj, const char* name, const std::string& expected) {
  py::array a = py::array::ensure(obj);
  if (!a) {
    PyErr_Clear();
    throw py::value_error(std::string(name) + " must be a real number array of shape " + expected + "; got " +
                          std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw py::value_error(std::string(name) + " must be a real number array of shape " + expected +
                          "; got dtype " + std::string(py::str(a.dtype())));
  return DArray::ensure(a);
}

// Rows of length k: a single (k,) vector or a batch (N, k).
struct Rows {
  DArray a;
  bool single = true;
  py::ssize_t n = 1;
  int k = 0;
  const double* row(py::ssize_t i) const { return a.data() + (single ? 0 : i * k); }
};

Rows as_rows(py::handle obj, const char* name, int k) {
  const std::string expected = "(" + std::to_string(k) + ",) or (N, " + std::to_string(k) + ")";
  Rows r;
  r.a = as_float_array(obj, name, expected);
  r.k = k;
  if (r.a.ndim() == 1 && r.a.shape(0) == k) {
    r.single = true;
    r.n = 1;
  } else if (r.a.ndim() == 2 && r.a.shape(1) == k) {
    r.single = false;
    r.n = r.a.shape(0);
  } else {
    throw py::value_error(std::string(name) + " must have shape " + expected + "; got shape " + shape_str(r.a));
  }
  // No NaN in, no NaN out: every value must be finite.
  for (py::ssize_t i = 0; i < r.n * k; ++i) {
    if (!std::isfinite(r.a.data()[i])) {
      const std::string where = r.single ? "" : " (row " + std::to_string(i / k) + ")";
      raise_core(g_ffplan_error, ErrorCode::AngleNotFinite, std::string(name) + " must be finite" + where);
    }
  }
  return r;
}

// Scalars or 1-D arrays of values (times, u, v, w).
struct Values {
  DArray a;
  bool single = true;
  py::ssize_t n = 1;
  double at(py::ssize_t i) const { return a.data()[single ? 0 : i]; }
};

Values as_values(py::handle obj, const char* name) {
  Values v;
  v.a = as_float_array(obj, name, "() or (N,)");
  if (v.a.ndim() == 0) {
    v.single = true;
    v.n = 1;
  } else if (v.a.ndim() == 1) {
    v.single = false;
    v.n = v.a.shape(0);
  } else {
    throw py::value_error(std::string(name) + " must be a scalar or have shape (N,); got shape " + shape_str(v.a));
  }
  return v;
}

// Common batch size of several inputs; single inputs broadcast against batches.
struct Batch {
  bool single = true;
  py::ssize_t n = 1;
};

Batch common_batch(std::initializer_list<std::pair<const char*, std::pair<bool, py::ssize_t>>> items) {
  Batch b;
  const char* first = nullptr;
  for (const auto& it : items) {
    if (it.second.first) continue;
    if (b.single) {
      b.single = false;
      b.n = it.second.second;
      first = it.first;
    } else if (it.second.second != b.n) {
      throw py::value_error(std::string(it.first) + " has " + std::to_string(it.second.second) + " rows but " + first +
                            " has " + std::to_string(b.n) + ": batched arguments must have the same N");
    }
  }
  return b;
}

std::pair<bool, py::ssize_t> bs(const Rows& r) { return {r.single, r.n}; }
std::pair<bool, py::ssize_t> bs(const Values& v) { return {v.single, v.n}; }

template <int K>
Eigen::Matrix<double, K, 1> vec(const Rows& r, py::ssize_t i) {
  Eigen::Matrix<double, K, 1> x;
  const double* p = r.row(i);
  for (int j = 0; j < K; ++j) x(j) = p[j];
  return x;
}

// Output array of shape inner (single) or (N, *inner).
py::array_t<double> make_out(const Batch& b, std::vector<py::ssize_t> inner) {
  if (!b.single) inner.insert(inner.begin(), b.n);
  return py::array_t<double>(inner);
}

py::array_t<double> to_numpy(const double* x, py::ssize_t n) {
  py::array_t<double> out(n);
  for (py::ssize_t i = 0; i < n; ++i) out.mutable_data()[i] = x[i];
  return out;
}
template <int K>
py::array_t<double> to_numpy(const Eigen::Matrix<double, K, 1>& x) {
  return to_numpy(x.data(), K);
}

V3 vec3_arg(py::handle obj, const char* name) {
  const std::string expected = "(3,)";
  DArray a = as_float_array(obj, name, expected);
  if (a.ndim() != 1 || a.shape(0) != 3)
    throw py::value_error(std::string(name) + " must have shape (3,); got shape " + shape_str(a));
  return V3(a.data()[0], a.data()[1], a.data()[2]);
}

double scalar_arg(py::handle obj, const char* name) {
  DArray a = as_float_array(obj, name, "()");
  if (a.ndim() != 0 && !(a.ndim() == 1 && a.shape(0) == 1))
    throw py::value_error(std::string(name) + " must be a real number (a scalar); got shape " + shape_str(a));
  return a.data()[0];
}

std::string fmt(double x, const char* f = "%.6g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

// ---------------------------------------------------------------------------------------------
// 3. params (params.hpp)
// ---------------------------------------------------------------------------------------------
Params make_params(py::handle m, py::handle I, py::handle l, py::handle r) {
  Params p;
  p.m = vec3_arg(m, "m");
  p.I = vec3_arg(I, "I");
  p.l = vec3_arg(l, "l");
  p.r = vec3_arg(r, "r");
  check(p.validate());
  return p;
}

std::string tuple_str(const V3& v) {
  return "(" + fmt(v(0), "%.10g") + ", " + fmt(v(1), "%.10g") + ", " + fmt(v(2), "%.10g") + ")";
}

void bind_params(py::module_& m) {
  py::class_<Params>(m, "SystemParams",
                     "Masses, inertias and lengths of the planar spacecraft (body 0) + 2-link arm (bodies 1, 2)\n"
                     "of the paper's Fig. 1, SI units. l_i: joint i to the CM of body i; r_i: CM of body i to\n"
                     "joint i+1 (r0: spacecraft CM to joint 1; r0 = 0 is the CM mount of Section III.B).\n"
                     "Immutable; validated on construction (ValueError / FfplanError naming the field).")
      .def(py::init(&make_params), "m"_a, "I"_a, "l"_a, "r"_a,
           "SystemParams(m, I, l, r): each a sequence of 3 floats (kg, kg m^2, m, m).\n"
           "Raises FfplanError (a ValueError) naming the first invalid field, e.g. 'm1 (upper-arm mass) must be > 0'.")
      .def_static("paper_example", &Params::paper_example, "The parameters of the paper's Table 1 (r0 = 0).")
      .def_property_readonly("m", [](const Params& p) { return to_numpy(p.m); }, "masses m0, m1, m2, kg")
      .def_property_readonly("I", [](const Params& p) { return to_numpy(p.I); }, "inertias I0, I1, I2 about each CM, kg m^2")
      .def_property_readonly("l", [](const Params& p) { return to_numpy(p.l); }, "l0, l1, l2: joint i to CM of body i, m")
      .def_property_readonly("r", [](const Params& p) { return to_numpy(p.r); }, "r0, r1, r2: CM of body i to joint i+1, m")
      .def_property_readonly("total_mass", &Params::total_mass, "M = m0 + m1 + m2, kg")
      .def("__repr__",
           [](const Params& p) {
             return "SystemParams(m=" + tuple_str(p.m) + ", I=" + tuple_str(p.I) + ", l=" + tuple_str(p.l) +
                    ", r=" + tuple_str(p.r) + ")";
           })
      .def("__eq__",
           [](const Params& a, py::object other) {
             if (!py::isinstance<Params>(other)) return false;
             const Params& b = other.cast<const Params&>();
             return a.m == b.m && a.I == b.I && a.l == b.l && a.r == b.r;
           },
           "other"_a)
      .def("__hash__",
           [](const Params& p) {
             return py::hash(py::make_tuple(tuple_str(p.m), tuple_str(p.I), tuple_str(p.l), tuple_str(p.r)));
           })
      .def(py::pickle(
          [](const Params& p) { return py::make_tuple(to_numpy(p.m), to_numpy(p.I), to_numpy(p.l), to_numpy(p.r)); },
          [](py::tuple t) {
            if (t.size() != 4) throw py::value_error("SystemParams pickle state must have 4 entries");
            return make_params(t[0], t[1], t[2], t[3]);
          }));
}

// ---------------------------------------------------------------------------------------------
// 4. dynamics (dynamics.hpp)
// ---------------------------------------------------------------------------------------------
void bind_dynamics(py::module_& m) {
  m.def(
      "pfaffian",
      [](const Params& p, py::object theta_obj) {
        const Rows th = as_rows(theta_obj, "theta", 3);
        const Batch b = common_batch({{"theta", bs(th)}});
        auto out = make_out(b, {3});
        const auto k = ffplan::inertia_constants(p);
        double* o = out.mutable_data();
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const V3 pqr = ffplan::pfaffian(k, vec<3>(th, i));  // Eq. 6
          for (int j = 0; j < 3; ++j) o[3 * i + j] = pqr(j);
        }
        return out;
      },
      "params"_a, "theta"_a,
      "[P, Q, R] of the Pfaffian form P dtheta0 + Q dtheta1 + R dtheta2 = 0 (Eqs. 5, 6).\n"
      "theta: absolute angles (theta0, theta1, theta2), rad, shape (3,) or (N, 3). Returns shape (3,) or (N, 3), kg m^2.");

  m.def(
      "angular_momentum",
      [](const Params& p, py::object theta_obj, py::object theta_dot_obj) -> py::object {
        const Rows th = as_rows(theta_obj, "theta", 3);
        const Rows thd = as_rows(theta_dot_obj, "theta_dot", 3);
        const Batch b = common_batch({{"theta", bs(th)}, {"theta_dot", bs(thd)}});
        const auto k = ffplan::inertia_constants(p);
        auto eval = [&](py::ssize_t i) { return ffplan::pfaffian(k, vec<3>(th, i)).dot(vec<3>(thd, i)); };  // Eq. 4
        if (b.single) return py::float_(eval(0));
        py::array_t<double> out(b.n);
        for (py::ssize_t i = 0; i < b.n; ++i) out.mutable_data()[i] = eval(i);
        return std::move(out);
      },
      "params"_a, "theta"_a, "theta_dot"_a,
      "Angular momentum about the system CM, D0 theta0_dot + D1 theta1_dot + D2 theta2_dot (Eq. 4), kg m^2/s.\n"
      "theta, theta_dot: absolute angles (rad) and rates (rad/s), shape (3,) or (N, 3). Returns a float or shape (N,).");

  m.def(
      "d_terms",
      [](const Params& p, py::object q_obj) {
        const Rows q = as_rows(q_obj, "q", 2);
        const Batch b = common_batch({{"q", bs(q)}});
        auto d = make_out(b, {3, 3});
        auto Dj = make_out(b, {3});
        auto D = make_out(b, {});
        const auto k = ffplan::inertia_constants(p);
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const auto t = ffplan::d_terms(k, vec<2>(q, i));  // Eq. A1
          for (int r = 0; r < 3; ++r) {
            for (int c = 0; c < 3; ++c) d.mutable_data()[9 * i + 3 * r + c] = t.d(r, c);
            Dj.mutable_data()[3 * i + r] = t.Dj(r);
          }
          D.mutable_data()[i] = t.D;
        }
        return py::make_tuple(d, Dj, D);
      },
      "params"_a, "q"_a,
      "The D-terms of Appendix A (Eq. A1) at relative joint angles q = (q1, q2), rad, shape (2,) or (N, 2).\n"
      "Returns (d, D_j, D): the symmetric 0d_ij matrix (3, 3), D_j = sum_i 0d_ij (3,), D = sum_j D_j; kg m^2.");

  m.def(
      "reduced_inertia",
      [](const Params& p, py::object q_obj) {
        const Rows q = as_rows(q_obj, "q", 2);
        const Batch b = common_batch({{"q", bs(q)}});
        auto out = make_out(b, {2, 2});
        const auto k = ffplan::inertia_constants(p);
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const M2 H = ffplan::reduced_inertia_with_derivatives(k, vec<2>(q, i)).H;  // Eq. A2
          for (int r = 0; r < 2; ++r)
            for (int c = 0; c < 2; ++c) out.mutable_data()[4 * i + 2 * r + c] = H(r, c);
        }
        return out;
      },
      "params"_a, "q"_a,
      "Reduced system inertia matrix H(q) of Eq. 1 (Appendix A, Eq. A2), kg m^2.\n"
      "q: relative joint angles (q1, q2), rad, shape (2,) or (N, 2). Returns shape (2, 2) or (N, 2, 2).");

  m.def(
      "coriolis",
      [](const Params& p, py::object q_obj, py::object qd_obj) {
        const Rows q = as_rows(q_obj, "q", 2);
        const Rows qd = as_rows(qd_obj, "q_dot", 2);
        const Batch b = common_batch({{"q", bs(q)}, {"q_dot", bs(qd)}});
        auto out = make_out(b, {2, 2});
        const auto k = ffplan::inertia_constants(p);
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const M2 C = ffplan::coriolis(ffplan::reduced_inertia_with_derivatives(k, vec<2>(q, i)), vec<2>(qd, i));
          for (int r = 0; r < 2; ++r)
            for (int c = 0; c < 2; ++c) out.mutable_data()[4 * i + 2 * r + c] = C(r, c);
        }
        return out;
      },
      "params"_a, "q"_a, "q_dot"_a,
      "Coriolis/centrifugal matrix C(q, q_dot) of Eq. 1 (not printed in the paper: derived from H(q) of Eq. A2\n"
      "by Christoffel symbols, so that dH/dt - 2C is skew). q (rad), q_dot (rad/s): shape (2,) or (N, 2).\n"
      "Returns shape (2, 2) or (N, 2, 2), kg m^2/s.");

  m.def(
      "joint_torques",
      [](const Params& p, py::object q_obj, py::object qd_obj, py::object qdd_obj) {
        const Rows q = as_rows(q_obj, "q", 2);
        const Rows qd = as_rows(qd_obj, "q_dot", 2);
        const Rows qdd = as_rows(qdd_obj, "q_ddot", 2);
        const Batch b = common_batch({{"q", bs(q)}, {"q_dot", bs(qd)}, {"q_ddot", bs(qdd)}});
        auto out = make_out(b, {2});
        const auto k = ffplan::inertia_constants(p);
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const V2 tau = ffplan::joint_torques(k, vec<2>(q, i), vec<2>(qd, i), vec<2>(qdd, i));  // Eq. 1
          out.mutable_data()[2 * i] = tau(0);
          out.mutable_data()[2 * i + 1] = tau(1);
        }
        return out;
      },
      "params"_a, "q"_a, "q_dot"_a, "q_ddot"_a,
      "Joint torques tau = H(q) q_ddot + C(q, q_dot) q_dot (Eq. 1), N m: tau_1 on the upper arm, tau_2 on the forearm.\n"
      "q (rad), q_dot (rad/s), q_ddot (rad/s^2): shape (2,) or (N, 2). Returns shape (2,) or (N, 2).");

  m.def(
      "spacecraft_rate",
      [](const Params& p, py::object q_obj, py::object qd_obj) -> py::object {
        const Rows q = as_rows(q_obj, "q", 2);
        const Rows qd = as_rows(qd_obj, "q_dot", 2);
        const Batch b = common_batch({{"q", bs(q)}, {"q_dot", bs(qd)}});
        auto eval = [&](py::ssize_t i) { return ffplan::spacecraft_rate(p, vec<2>(q, i), vec<2>(qd, i)); };  // Eq. 3
        if (b.single) return py::float_(eval(0));
        py::array_t<double> out(b.n);
        for (py::ssize_t i = 0; i < b.n; ++i) out.mutable_data()[i] = eval(i);
        return std::move(out);
      },
      "params"_a, "q"_a, "q_dot"_a,
      "Spacecraft rate theta0_dot that keeps the angular momentum zero (Eqs. 2-3), rad/s.\n"
      "q (rad), q_dot (rad/s): shape (2,) or (N, 2). Returns a float or shape (N,).");
}

// ---------------------------------------------------------------------------------------------
// 5. transform (transform.hpp: CM mount, r0 = 0; general_transform.hpp: r0 > 0, dispatched on r0)
// ---------------------------------------------------------------------------------------------
bool cm_mount(const Params& p) { return p.r(0) == 0.0; }

ffplan::GeneralCoefficients<double> general_coefficients_or_raise(const Params& p) {
  return value_or_raise(ffplan::general_coefficients(p));
}

// The general-mount transform (general_transform.hpp; r0 > 0): u = sum e_k theta_k, v = |Z|^2, w = arg Z.
py::object general_forward_py(const Params& p, const Rows& th, py::object w_ref_obj) {
  const bool has_ref = !w_ref_obj.is_none();
  Values wr;
  if (has_ref) wr = as_values(w_ref_obj, "w_ref");
  const Batch b = common_batch({{"theta", bs(th)}, {"w_ref", has_ref ? bs(wr) : std::make_pair(true, py::ssize_t(1))}});
  auto one = [&](py::ssize_t i) {
    const auto r = has_ref ? ffplan::transform_forward_general(p, vec<3>(th, i), wr.at(i))  // Eq. 8 (derived)
                           : ffplan::transform_forward_general(p, vec<3>(th, i));
    if (!r) raise_core(g_ffplan_error, r.code(), std::string(r.message()) + (b.single ? "" : " (row " + std::to_string(i) + ")"));
    return r.value;
  };
  if (b.single) {
    const V3 uvw = one(0);
    return py::make_tuple(uvw(0), uvw(1), uvw(2));
  }
  py::array_t<double> u(b.n), v(b.n), w(b.n);
  for (py::ssize_t i = 0; i < b.n; ++i) {
    const V3 uvw = one(i);
    u.mutable_data()[i] = uvw(0);
    v.mutable_data()[i] = uvw(1);
    w.mutable_data()[i] = uvw(2);
  }
  return py::make_tuple(u, v, w);
}

// Newton inverse of the general transform from theta_guess; a batch is tracked by continuation
// (general_track_path: each sample warm-started from the previous solution).
py::array_t<double> general_inverse_py(const Params& p, const Values& u, const Values& v, const Values& w,
                                       const Batch& b, const V3& guess) {
  const auto c = general_coefficients_or_raise(p);
  auto out = make_out(b, {3});
  if (b.single) {
    const V3 th = value_or_raise(ffplan::general_inverse(c, u.at(0), v.at(0), w.at(0), guess));
    for (int j = 0; j < 3; ++j) out.mutable_data()[j] = th(j);
    return out;
  }
  std::vector<V3> uvw(static_cast<size_t>(b.n)), th(static_cast<size_t>(b.n));
  for (py::ssize_t i = 0; i < b.n; ++i) uvw[i] = V3(u.at(i), v.at(i), w.at(i));
  ffplan::Result<ffplan::TrackInfo<double>> r;
  if (b.n > 0) r = ffplan::general_track_path(c, uvw.data(), static_cast<int>(b.n), guess, th.data());
  if (b.n > 0 && !r)
    raise_core(g_ffplan_error, r.code(),
               std::string(r.message()) + " (at sample " + std::to_string(r.value.solved) + " of " + std::to_string(b.n) + ")");
  for (py::ssize_t i = 0; i < b.n; ++i)
    for (int j = 0; j < 3; ++j) out.mutable_data()[3 * i + j] = th[i](j);
  return out;
}

void bind_transform(py::module_& m) {
  m.def(
      "cm_coefficients",
      [](const Params& p) {
        const auto a = value_or_raise(ffplan::cm_coefficients(p));  // Eq. 22
        const double x[4] = {a.alpha0, a.alpha1, a.alpha2, a.alpha3};
        return to_numpy(x, 4);
      },
      "params"_a,
      "alpha0..alpha3 of Eq. 22 (the CM-mount Pfaffian, Eq. 21), kg m^2, shape (4,).\n"
      "Raises FfplanError (MountNotAtCM) when r0 != 0.");

  m.def(
      "transform_forward",
      [](const Params& p, py::object theta_obj, py::object w_ref_obj) -> py::object {
        const Rows th = as_rows(theta_obj, "theta", 3);
        if (!cm_mount(p)) return general_forward_py(p, th, w_ref_obj);
        if (!w_ref_obj.is_none())
          throw py::value_error("w_ref applies to the general transform (r0 > 0), where w = arg Z is multivalued; "
                                "with r0 = 0, w = theta1 (Eq. 25c) and w_ref must be None");
        const Batch b = common_batch({{"theta", bs(th)}});
        if (b.single) {
          const V3 uvw = value_or_raise(ffplan::transform_forward(p, vec<3>(th, 0)));  // Eq. 25
          return py::make_tuple(uvw(0), uvw(1), uvw(2));
        }
        py::array_t<double> u(b.n), v(b.n), w(b.n);
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const V3 uvw = value_or_raise(ffplan::transform_forward(p, vec<3>(th, i)));  // Eq. 25
          u.mutable_data()[i] = uvw(0);
          v.mutable_data()[i] = uvw(1);
          w.mutable_data()[i] = uvw(2);
        }
        return py::make_tuple(u, v, w);
      },
      "params"_a, "theta"_a, "w_ref"_a = py::none(),
      "(u, v, w) mapping the momentum constraint (Eq. 5) to du + v dw = 0 (Eq. 7), i.e. du + v dw = P dtheta0 +\n"
      "Q dtheta1 + R dtheta2 (Eq. 8). theta: absolute angles, rad, shape (3,) or (N, 3). Returns three floats or\n"
      "three (N,) arrays.\n"
      "r0 = 0 (CM mount): Eq. 25, w = theta1; w_ref must be None.\n"
      "r0 > 0: the corrected Eq. 19 (the printed Eqs. 19b/19c fail Eq. 8; docs/general_mount.md), with the\n"
      "virtual manipulator Z = g0 e^{i theta0} + g1 e^{i theta1} + g2 e^{i theta2}: u = sum e_k theta_k (kg m^2),\n"
      "v = |Z|^2 in [rho_min^2, rho_max^2], w = arg Z, in (-pi, pi] or, with w_ref (a scalar or (N,) array),\n"
      "the representative closest to w_ref (per row; np.unwrap(w) makes a sampled path continuous).\n"
      "Raises FfplanError for non-finite angles, ChartBoundary where |Z| ~ 0 (w undefined), DegenerateCoupling.");

  m.def(
      "transform_inverse",
      [](const Params& p, py::object u_obj, py::object v_obj, py::object w_obj, int branch, int turns,
         py::object guess_obj) {
        const Values u = as_values(u_obj, "u"), v = as_values(v_obj, "v"), w = as_values(w_obj, "w");
        const Batch b = common_batch({{"u", bs(u)}, {"v", bs(v)}, {"w", bs(w)}});
        if (!cm_mount(p)) {
          if (guess_obj.is_none())
            throw py::value_error(
                "theta_guess is required for r0 > 0: the general inverse has many solutions (a self-motion of the "
                "virtual manipulator per (u, v, w)) and Newton's method returns the one on theta_guess's sheet");
          if (branch != 1 || turns != 0)
            throw py::value_error("branch and turns select the solution of the CM inverse (Eq. 26, r0 = 0); for "
                                  "r0 > 0 the solution is selected by theta_guess");
          return general_inverse_py(p, u, v, w, b, vec3_arg(guess_obj, "theta_guess"));
        }
        if (!guess_obj.is_none())
          throw py::value_error("theta_guess applies to the general inverse (r0 > 0); with r0 = 0 the solution of "
                                "Eq. 26 is selected by branch and turns, and theta_guess must be None");
        if (branch != 1 && branch != -1) raise_core(g_ffplan_error, ErrorCode::BranchInvalid, "branch must be +1 or -1");
        auto out = make_out(b, {3});
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const V3 th =
              value_or_raise(ffplan::transform_inverse(p, u.at(i), v.at(i), w.at(i), ffplan::Branch{branch, turns}));  // Eq. 26
          for (int j = 0; j < 3; ++j) out.mutable_data()[3 * i + j] = th(j);
        }
        return out;
      },
      "params"_a, "u"_a, "v"_a, "w"_a, "branch"_a = 1, "turns"_a = 0, "theta_guess"_a = py::none(),
      "Absolute angles (rad) from (u, v, w); u, v, w: scalars or (N,) arrays. Returns shape (3,) or (N, 3).\n"
      "r0 = 0: Eq. 26 on the given branch: theta2 - theta1 = branch * arccos(h) + 2 pi turns, h = (v - alpha1) /\n"
      "(2 alpha3) (Eq. 31); FfplanError (InverseOutOfDomain) where |h| > 1 (Eq. 27 violated).\n"
      "r0 > 0: the inverse of the corrected Eq. 19 (see transform_forward) by damped Newton on Z(theta) =\n"
      "sqrt(v) e^{iw}, sum e_k theta_k = u from theta_guess (required, shape (3,)): the solution on the guess's\n"
      "sheet. (N,) inputs are tracked by continuation, each sample warm-started from the previous solution, so\n"
      "the rows form a continuous joint path; a jump across a fold or no nearby solution raises FfplanError\n"
      "(SingularJacobian, NoConvergence, InverseOutOfDomain where v is outside [rho_min^2, rho_max^2]) with the\n"
      "failing sample. branch and turns must keep their defaults.");
}

// ---------------------------------------------------------------------------------------------
// 6. planner (planner.hpp)
// ---------------------------------------------------------------------------------------------
/// Arrays of a sampled plan (what Plan.sample returns): attribute and mapping access.
struct Trajectory {
  py::object t, theta, theta_dot, theta_ddot, q, q_dot, q_ddot, tau, u, v, w, h;
  static const std::vector<const char*>& keys() {
    static const std::vector<const char*> k = {"t", "theta", "theta_dot", "theta_ddot", "q", "q_dot",
                                               "q_ddot", "tau", "u", "v", "w", "h"};
    return k;
  }
  py::object get(const std::string& key) const {
    const py::object* f[] = {&t, &theta, &theta_dot, &theta_ddot, &q, &q_dot, &q_ddot, &tau, &u, &v, &w, &h};
    for (size_t i = 0; i < keys().size(); ++i)
      if (key == keys()[i]) return *f[i];
    throw py::key_error(key);
  }
  py::dict as_dict() const {
    py::dict d;
    for (const char* k : keys()) d[k] = get(k);
    return d;
  }
};

template <class PlanT>
Trajectory sample_plan(const PlanT& pl, py::object t_obj) {
  const Values t = as_values(t_obj, "t");
  const Batch b = common_batch({{"t", bs(t)}});
  auto tt = make_out(b, {});
  auto th = make_out(b, {3}), thd = make_out(b, {3}), thdd = make_out(b, {3});
  auto q = make_out(b, {2}), qd = make_out(b, {2}), qdd = make_out(b, {2}), tau = make_out(b, {2});
  auto u = make_out(b, {}), v = make_out(b, {}), w = make_out(b, {}), h = make_out(b, {});
  for (py::ssize_t i = 0; i < b.n; ++i) {
    const auto st = value_or_raise(ffplan::evaluate(pl, t.at(i)));
    tt.mutable_data()[i] = st.t;
    for (int j = 0; j < 3; ++j) {
      th.mutable_data()[3 * i + j] = st.theta(j);
      thd.mutable_data()[3 * i + j] = st.theta_dot(j);
      thdd.mutable_data()[3 * i + j] = st.theta_ddot(j);
    }
    for (int j = 0; j < 2; ++j) {
      q.mutable_data()[2 * i + j] = st.q(j);
      qd.mutable_data()[2 * i + j] = st.q_dot(j);
      qdd.mutable_data()[2 * i + j] = st.q_ddot(j);
      tau.mutable_data()[2 * i + j] = st.tau(j);
    }
    u.mutable_data()[i] = st.u;
    v.mutable_data()[i] = st.v;
    w.mutable_data()[i] = st.w;
    h.mutable_data()[i] = st.h;
  }
  return Trajectory{tt, th, thd, thdd, q, qd, qdd, tau, u, v, w, h};
}

// The HOutOfRange message of plan() with where h leaves [-1, 1]; PlanningError for every core failure.
[[noreturn]] void raise_planning(const ffplan::Result<PlanD>& r) {
  std::string msg = r.message();
  if (r.code() == ErrorCode::HOutOfRange) {
    const auto& hr = r.value.h_range;
    const double deg = 180.0 / ffplan::pi<double>();
    msg += "; on this path h ranges over [" + fmt(hr.min, "%.6g") + ", " + fmt(hr.max, "%.6g") +
           "] (min at w = theta1 = " + fmt(hr.arg_min * deg, "%.4g") + " deg, max at w = theta1 = " +
           fmt(hr.arg_max * deg, "%.4g") + " deg), but Eq. 27 needs -1 < h < 1";
  }
  raise_core(g_planning_error, r.code(), msg);
}

constexpr int kMinDegree = 4, kMaxDegree = 3 + ffplan::kMaxShape;  // u(w) of degree 4 (Eq. 28) .. 11

int degree_arg(py::handle obj) {
  if (py::isinstance<py::bool_>(obj) || !PyIndex_Check(obj.ptr()))
    throw py::value_error("degree must be an integer between " + std::to_string(kMinDegree) + " and " +
                          std::to_string(kMaxDegree) + "; got " + std::string(py::str(py::type::of(obj).attr("__name__"))));
  int overflow = 0;
  const long d = PyLong_AsLongAndOverflow(py::reinterpret_steal<py::object>(PyNumber_Index(obj.ptr())).ptr(), &overflow);
  if (overflow) throw py::value_error("degree (of u(w), Eq. 28) must be between 4 and 11; got a huge integer");
  if (d < kMinDegree || d > kMaxDegree)
    throw py::value_error("degree (of u(w), Eq. 28) must be between " + std::to_string(kMinDegree) + " and " +
                          std::to_string(kMaxDegree) + "; got " + std::to_string(d));
  return static_cast<int>(d);
}

// b4=1.0 as one object, so that plan() can tell an explicit b4 from the default when `shape` is given.
PyObject* g_b4_default = nullptr;

PlanD plan_or_raise(const Params& p, py::object theta_in_obj, py::object theta_fin_obj, py::object T_obj,
                    py::object b4_obj, py::object degree_obj, py::object shape_obj) {
  const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
  const V3 th_fin = vec3_arg(theta_fin_obj, "theta_fin");
  const double T = scalar_arg(T_obj, "T");
  const int degree = degree_arg(degree_obj);
  const int n_shape = degree - 3;
  ffplan::Result<PlanD> r;
  if (!shape_obj.is_none()) {
    DArray a = as_float_array(shape_obj, "shape", "(degree - 3,)");
    if (a.ndim() != 1 || a.shape(0) != n_shape)
      throw py::value_error("shape must have shape (degree - 3,) = (" + std::to_string(n_shape) + ",) for degree " +
                            std::to_string(degree) + " (shape[0] is b4); got shape " + shape_str(a));
    if (b4_obj.is_none())
      throw py::value_error("b4=None (choose the coefficients by maximum margin) and shape cannot both be given");
    if (!b4_obj.is(py::handle(g_b4_default)) && scalar_arg(b4_obj, "b4") != a.data()[0])
      throw py::value_error("b4 = " + fmt(scalar_arg(b4_obj, "b4")) + " disagrees with shape[0] = " + fmt(a.data()[0]) +
                            ": shape[0] is b4; give one of them");
    r = ffplan::plan_with_shape(p, th_in, th_fin, T, a.data(), n_shape);  // Eqs. 28-31, degree 3 + n_shape
  } else if (b4_obj.is_none()) {
    r = ffplan::plan_max_margin(p, th_in, th_fin, T, degree);  // free coefficients by maximum margin
  } else {
    const double b4 = scalar_arg(b4_obj, "b4");
    if (degree == 4) {
      r = ffplan::plan(p, th_in, th_fin, T, b4);  // Eqs. 28-31
    } else {
      double e[ffplan::kMaxShape] = {b4};
      r = ffplan::plan_with_shape(p, th_in, th_fin, T, e, n_shape);  // (b4, 0, ..., 0)
    }
  }
  if (!r) raise_planning(r);
  return r.value;
}

std::string plan_repr(const PlanD& pl) {
  std::string s = "Plan(T=" + fmt(pl.T) + ", theta_in=" + tuple_str(pl.theta_in) + ", theta_fin=" + tuple_str(pl.theta_fin) +
                  ", b4=" + fmt(pl.b4()) + ", h=[" + fmt(pl.h_range.min, "%.6g") + ", " + fmt(pl.h_range.max, "%.6g") +
                  "], branch=" + std::to_string(pl.branch.sign) + ")";
  return s;
}

// ---- general mount point (general_planner.hpp): r0 > 0, and method="numeric" for any r0 ----
using GeneralPlanD = ffplan::GeneralPlan<double>;

/// What plan() returns for r0 > 0 (and method="numeric"): the core's GeneralPlan and, when method="auto" fell
/// back to the numeric planner, why the analytic planner refused.
struct GeneralPlanPy {
  GeneralPlanD pl;
  ErrorCode fallback_code = ErrorCode::Ok;  // Ok: no fallback happened
  std::string fallback_message;
  explicit GeneralPlanPy(const GeneralPlanD& p, ErrorCode code = ErrorCode::Ok, std::string msg = {})
      : pl(p), fallback_code(code), fallback_message(std::move(msg)) {}
  bool analytic() const { return pl.method == ffplan::PlanMethod::Analytic; }
};

enum class Method { Auto, Analytic, Numeric };

Method method_arg(py::handle obj) {
  if (py::isinstance<py::str>(obj)) {
    const std::string s = obj.cast<std::string>();
    if (s == "auto") return Method::Auto;
    if (s == "analytic") return Method::Analytic;
    if (s == "numeric") return Method::Numeric;
  }
  throw py::value_error("method must be 'auto', 'analytic' or 'numeric'; got " + std::string(py::repr(obj)));
}

// Errors in the arguments themselves: no other planner can do better, so method="auto" does not fall back.
bool is_input_error(ErrorCode c) {
  switch (c) {
    case ErrorCode::ParamNotFinite:
    case ErrorCode::MassNotPositive:
    case ErrorCode::InertiaNotPositive:
    case ErrorCode::LengthNegative:
    case ErrorCode::ParamOutOfRange:
    case ErrorCode::AngleNotFinite:
    case ErrorCode::AngleOutOfRange:
    case ErrorCode::DurationInvalid:
    case ErrorCode::ShapeNotFinite:
    case ErrorCode::TimeNotFinite: return true;
    default: return false;
  }
}

// The core's message, with where v leaves the annulus for HOutOfRange.
std::string general_refusal(const ffplan::Result<GeneralPlanD>& r) {
  std::string msg = r.message();
  const std::string cpp_names = "b4_interval_general() and reachable_attitudes_general()";
  const auto at = msg.find(cpp_names);  // the Python names of these functions
  if (at != std::string::npos) msg.replace(at, cpp_names.size(), "ffplan.b4_interval() and ffplan.reachable_attitudes()");
  if (r.code() == ErrorCode::HOutOfRange) {
    const GeneralPlanD& pl = r.value;
    const double deg = 180.0 / ffplan::pi<double>();
    msg += "; on this path v ranges over [" + fmt(pl.v_range.min) + ", " + fmt(pl.v_range.max) + "] kg m^2 (min at w = " +
           fmt(pl.v_range.arg_min * deg, "%.4g") + " deg, max at w = " + fmt(pl.v_range.arg_max * deg, "%.4g") +
           " deg), but the annulus is (" + fmt(pl.c.v_min()) + ", " + fmt(pl.c.v_max()) + ") kg m^2";
  }
  return msg;
}

// b4=None for r0 > 0: the core's plan_general_max_margin; on refusal, the message says why in numbers.
ffplan::Result<GeneralPlanD> plan_general_max_margin(const Params& p, const V3& th_in, const V3& th_fin, double T,
                                                     std::string& msg) {
  const auto r = ffplan::plan_general_max_margin(p, th_in, th_fin, T);
  if (!r && r.code() == ErrorCode::Unreachable) {
    const auto iv = ffplan::b4_interval_general(p, th_in, th_fin);
    if (iv) {
      const auto& I = iv.value;
      msg = I.v_empty ? std::string("no b4 keeps v(w) inside the annulus (rho_min^2, rho_max^2) on the whole path for "
                                    "this goal (the v-domain b4 interval is empty)")
                      : "no b4 of the v-domain interval (" + fmt(I.v_lo) + ", " + fmt(I.v_hi) +
                            ") makes a plan that passes the fold and sheet checks for this goal (" +
                            std::to_string(I.samples_ok) + " of " + std::to_string(I.samples) + " samples passed)";
    }
  }
  return r;
}

GeneralPlanPy numeric_or_raise(const Params& p, const V3& th_in, const V3& th_fin, double T) {
  ffplan::Result<GeneralPlanD> r;
  {
    py::gil_scoped_release release;
    r = ffplan::plan_numeric(p, th_in, th_fin, T);
  }
  if (!r) raise_core(g_planning_error, r.code(), r.message());
  return GeneralPlanPy(r.value);
}

py::object plan_dispatch(const Params& p, py::object theta_in_obj, py::object theta_fin_obj, py::object T_obj,
                         py::object b4_obj, py::object degree_obj, py::object shape_obj, py::object method_obj) {
  const Method method = method_arg(method_obj);
  if (cm_mount(p) && method != Method::Numeric)  // Section III.B, exact, as before
    return py::cast(plan_or_raise(p, theta_in_obj, theta_fin_obj, T_obj, b4_obj, degree_obj, shape_obj));
  const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
  const V3 th_fin = vec3_arg(theta_fin_obj, "theta_fin");
  const double T = scalar_arg(T_obj, "T");
  const int degree = degree_arg(degree_obj);
  const int n_shape = degree - 3;
  const bool b4_given = !b4_obj.is(py::handle(g_b4_default));
  if (method == Method::Numeric) {
    if (!shape_obj.is_none() || degree != 4 || b4_given)
      throw py::value_error("b4, degree and shape describe u(w) of the analytic planner; method='numeric' plans the "
                            "joint path directly (quintic + Legendre shape terms) and takes none of them");
    return py::cast(numeric_or_raise(p, th_in, th_fin, T));
  }
  ffplan::Result<GeneralPlanD> r;
  std::string msg;
  if (b4_obj.is_none()) {
    if (!shape_obj.is_none())
      throw py::value_error("b4=None (choose the coefficients by maximum margin) and shape cannot both be given");
    if (degree > 4)
      throw py::value_error("b4=None with degree > 4 (all free coefficients by maximum margin) is only available for "
                            "the CM mount (r0 = 0); for r0 > 0 use degree 4, or give b4 or shape");
    py::gil_scoped_release release;
    r = plan_general_max_margin(p, th_in, th_fin, T, msg);
  } else if (!shape_obj.is_none()) {
    DArray a = as_float_array(shape_obj, "shape", "(degree - 3,)");
    if (a.ndim() != 1 || a.shape(0) != n_shape)
      throw py::value_error("shape must have shape (degree - 3,) = (" + std::to_string(n_shape) + ",) for degree " +
                            std::to_string(degree) + " (shape[0] is b4); got shape " + shape_str(a));
    if (b4_given && scalar_arg(b4_obj, "b4") != a.data()[0])
      throw py::value_error("b4 = " + fmt(scalar_arg(b4_obj, "b4")) + " disagrees with shape[0] = " + fmt(a.data()[0]) +
                            ": shape[0] is b4; give one of them");
    std::vector<double> e(a.data(), a.data() + n_shape);
    py::gil_scoped_release release;
    r = ffplan::plan_general_with_shape(p, th_in, th_fin, T, e.data(), n_shape);  // Eqs. 17, 28-30 for any r0
  } else {
    double e[ffplan::kMaxShape] = {scalar_arg(b4_obj, "b4")};
    py::gil_scoped_release release;
    r = ffplan::plan_general_with_shape(p, th_in, th_fin, T, e, n_shape);  // (b4, 0, ..., 0)
  }
  if (r) return py::cast(GeneralPlanPy(r.value));
  if (msg.empty()) msg = general_refusal(r);
  if (method == Method::Analytic || is_input_error(r.code())) raise_core(g_planning_error, r.code(), msg);
  // method="auto": the numeric planner (any goal it can reach), saying why in .fallback / .method.
  ffplan::Result<GeneralPlanD> rn;
  {
    py::gil_scoped_release release;
    rn = ffplan::plan_numeric(p, th_in, th_fin, T);
  }
  if (!rn)
    raise_core(g_planning_error, rn.code(),
               std::string("the analytic planner refused (") + ffplan::to_string(r.code()) + ": " + msg +
                   ") and the numeric fallback failed: " + rn.message());
  return py::cast(GeneralPlanPy(rn.value, r.code(), msg));
}

std::string general_plan_repr(const GeneralPlanPy& g) {
  const GeneralPlanD& pl = g.pl;
  std::string s = "GeneralPlan(method='" + std::string(ffplan::to_string(pl.method)) + "', T=" + fmt(pl.T) +
                  ", theta_in=" + tuple_str(pl.theta_in) + ", theta_fin=" + tuple_str(pl.theta_fin);
  if (g.analytic())
    s += ", b4=" + fmt(pl.b4()) + ", margin=" + fmt(pl.margin()) + ", min_fold_distance=" + fmt(pl.min_fold_distance);
  else
    s += ", residual=" + fmt(pl.residual, "%.3e");
  if (g.fallback_code != ErrorCode::Ok) s += std::string(", fallback='") + ffplan::to_string(g.fallback_code) + "'";
  return s + ")";
}

void bind_general_plan(py::module_& m) {
  using GP = GeneralPlanPy;
  // Analytic-only (a) and numeric-only (n) attributes are None on the other kind of plan.
  auto a_float = [](double GeneralPlanD::*f) {
    return [f](const GP& g) -> py::object { return g.analytic() ? py::object(py::float_(g.pl.*f)) : py::object(py::none()); };
  };
  py::class_<GP>(m, "GeneralPlan",
                 "A planned rest-to-rest maneuver for any mount point r0 >= 0 (docs/general_mount.md), made by plan() for\n"
                 "r0 > 0 (or method='numeric'). method 'analytic': the scheme of Eqs. 17, 28-30 with the corrected Eq. 19\n"
                 "(u = sum e_k theta_k, v = |Z|^2, w = arg Z): w = f(t) the quintic (Eq. 17a), u = g(w) the quartic with\n"
                 "free b4, v = -g'(w) (Eq. 17c) strictly inside the annulus (exact), the joint path by Newton continuation\n"
                 "on 256 knots with fold and sheet checks. method 'numeric': q(t) = quintic + Legendre shape terms with\n"
                 "theta0(T) = theta0_fin by quadrature of Eq. 3. Same interface as Plan where meaningful; attributes of\n"
                 "the other method are None.")
      .def_property_readonly("method", [](const GP& g) { return std::string(ffplan::to_string(g.pl.method)); },
                             "'analytic' or 'numeric': which planner made this plan")
      .def_property_readonly("fallback", [](const GP& g) -> py::object {
             if (g.fallback_code == ErrorCode::Ok) return py::none();
             return py::str(std::string(ffplan::to_string(g.fallback_code)) + ": " + g.fallback_message); },
           "with method='auto': why the analytic planner refused ('Code: message') before the numeric one made\n"
           "this plan; None when no fallback happened")
      .def_property_readonly("fallback_code", [](const GP& g) -> py::object {
             return g.fallback_code == ErrorCode::Ok ? py::object(py::none()) : error_code_member(g.fallback_code); },
           "the ErrorCode of the analytic planner's refusal (see fallback), or None")
      .def_property_readonly("T", [](const GP& g) { return g.pl.T; }, "duration, s")
      .def_property_readonly("theta_in", [](const GP& g) { return to_numpy(g.pl.theta_in); }, "start angles, rad (3,)")
      .def_property_readonly("theta_fin", [](const GP& g) { return to_numpy(g.pl.theta_fin); }, "goal angles, rad (3,)")
      .def_property_readonly("params", [](const GP& g) { return g.pl.params; }, "the SystemParams planned for")
      .def_property_readonly("b4", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.b4())) : py::object(py::none()); },
           "analytic: the free coefficient of the bump b4 (w - w_in)^2 (w - w_fin)^2 in u(w) (as Eq. 28)")
      .def_property_readonly("shape", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(to_numpy(g.pl.shape, g.pl.n_shape)) : py::object(py::none()); },
           "analytic: the degree - 3 free coefficients of u(w) (shape[0] is b4), as Plan.shape")
      .def_property_readonly("degree", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::int_(3 + g.pl.n_shape)) : py::object(py::none()); },
           "analytic: degree of u(w) (4: the quartic of Eq. 28)")
      .def_property_readonly("margin", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.margin())) : py::object(py::none()); },
           "analytic: min over the path of 1 - |h|, h = (v - v_mid) / v_half: how far v stays inside the annulus\n"
           "(rho_min^2, rho_max^2) (exact; the analogue of Eq. 27)")
      .def_property_readonly("h_min", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_((g.pl.v_range.min - g.pl.v_mid) / g.pl.v_half)) : py::object(py::none()); },
           "analytic: exact min of h = (v - v_mid) / v_half on the path")
      .def_property_readonly("h_max", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_((g.pl.v_range.max - g.pl.v_mid) / g.pl.v_half)) : py::object(py::none()); },
           "analytic: exact max of h on the path")
      .def_property_readonly("h_in", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.h_s(0.0))) : py::object(py::none()); }, "analytic: h at the start")
      .def_property_readonly("h_fin", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.h_s(1.0))) : py::object(py::none()); }, "analytic: h at the goal")
      .def_property_readonly("v_min", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.v_range.min)) : py::object(py::none()); },
           "analytic: exact min of v = -du/dw (Eq. 17c) on the path, kg m^2")
      .def_property_readonly("v_max", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.v_range.max)) : py::object(py::none()); },
           "analytic: exact max of v on the path, kg m^2")
      .def_property_readonly("w_at_v_min", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.v_range.arg_min)) : py::object(py::none()); },
           "analytic: w = arg Z (rad) where v (and h) is smallest")
      .def_property_readonly("w_at_v_max", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.v_range.arg_max)) : py::object(py::none()); },
           "analytic: w = arg Z (rad) where v (and h) is largest")
      .def_property_readonly("w_at_h_min", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.v_range.arg_min)) : py::object(py::none()); },
           "analytic: w = arg Z (rad) where h is smallest (as Plan.w_at_h_min; equal to w_at_v_min)")
      .def_property_readonly("w_at_h_max", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::float_(g.pl.v_range.arg_max)) : py::object(py::none()); },
           "analytic: w = arg Z (rad) where h is largest")
      .def_property_readonly("v_annulus", [](const GP& g) -> py::object {
             if (!g.pl.has_transform) return py::none();
             return py::make_tuple(g.pl.c.v_min(), g.pl.c.v_max()); },
           "(rho_min^2, rho_max^2), kg m^2: the range of v = |Z|^2 over all configurations (None if the transform\n"
           "is degenerate)")
      .def_property_readonly("g", [](const GP& g) -> py::object {
             if (!g.pl.has_transform) return py::none();
             const double x[3] = {g.pl.c.g0, g.pl.c.g1, g.pl.c.g2};
             return to_numpy(x, 3); },
           "virtual-manipulator lengths g0, g1, g2 (Z = sum g_k e^{i theta_k}), sqrt(kg) m")
      .def_property_readonly("e", [](const GP& g) -> py::object {
             if (!g.pl.has_transform) return py::none();
             const double x[3] = {g.pl.c.e0, g.pl.c.e1, g.pl.c.e2};
             return to_numpy(x, 3); },
           "coefficients e0, e1, e2 of u = sum e_k theta_k, kg m^2")
      .def_property_readonly("w_in", a_float(&GeneralPlanD::w_in), "analytic: w = arg Z at the start, in (-pi, pi], rad")
      .def_property_readonly("w_fin", a_float(&GeneralPlanD::w_fin),
                             "analytic: w at the goal: the representative of arg Z(theta_fin) closest to w_in, rad")
      .def_property_readonly("uvw_in", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::make_tuple(g.pl.u_in, g.pl.v_in, g.pl.w_in)) : py::object(py::none()); },
           "analytic: (u, v, w) at the start")
      .def_property_readonly("uvw_fin", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::make_tuple(g.pl.u_fin, g.pl.v_fin, g.pl.w_fin)) : py::object(py::none()); },
           "analytic: (u, v, w) at the goal")
      .def_property_readonly("sheet", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::int_(g.pl.det_sign)) : py::object(py::none()); },
           "analytic: sign of det d(u, X, Y)/dtheta on the sheet followed (+1 or -1; the analogue of Plan.branch)")
      .def_property_readonly("knots", [](const GP& g) {
             py::array_t<double> out(std::vector<py::ssize_t>{ffplan::kGeneralKnots, 3});
             for (int k = 0; k < ffplan::kGeneralKnots; ++k)
               for (int j = 0; j < 3; ++j) out.mutable_data()[3 * k + j] = g.pl.knots[k](j);
             return out; },
           "theta (rad) at the K = 256 stored knots, shape (K, 3): s_k = k / (K - 1) with s = (w - w_in) / (w_fin -\n"
           "w_in) (analytic: the continuation grid) or s = t / T (numeric)")
      .def_property_readonly("min_fold_distance", a_float(&GeneralPlanD::min_fold_distance),
                             "analytic: smallest distance from a fold (sigma_min / sigma_max of the scaled d(u, X, Y)/dtheta,\n"
                             "0 on a fold) met along the path")
      .def_property_readonly("max_knot_jump", a_float(&GeneralPlanD::max_knot_jump),
                             "analytic: largest |theta_k - theta_{k-1}|_inf between knots, rad")
      .def_property_readonly("end_mismatch", a_float(&GeneralPlanD::end_mismatch),
                             "analytic: |theta(last knot) - theta_fin|_inf of the continuation before snapping, rad")
      .def_property_readonly("coefficients", [](const GP& g) -> py::object {
             if (g.analytic()) return py::none();
             const int n = g.pl.n_numeric;
             py::array_t<double> out(std::vector<py::ssize_t>{2, n});
             for (int i = 0; i < 2; ++i)
               for (int j = 0; j < n; ++j) out.mutable_data()[n * i + j] = g.pl.coef[i][j];
             return std::move(out); },
           "numeric: shape coefficients c_ij (rad), shape (2, n): q_i(s) = q_i_in + (q_i_fin - q_i_in) sigma(s) +\n"
           "sum_j c_ij 64 s^3 (1 - s)^3 P_j(2 s - 1), s = t / T")
      .def_property_readonly("residual", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::none()) : py::object(py::float_(g.pl.residual)); },
           "numeric: theta0(T) - theta0_fin from the quadrature of Eq. 3, rad")
      .def_property_readonly("iterations", [](const GP& g) -> py::object {
             return g.analytic() ? py::object(py::none()) : py::object(py::int_(g.pl.iterations)); },
           "numeric: Gauss-Newton iterations used")
      .def("peaks", [](const GP& g, int n_samples) {
             if (n_samples < 2) throw py::value_error("n_samples must be >= 2; got " + std::to_string(n_samples));
             return value_or_raise(ffplan::peaks_general(g.pl, n_samples)); },
           "n_samples"_a = 2001, "Peak |q_dot|, |theta0_dot| and |tau| (Eq. 1) over n_samples uniform times on [0, T].")
      .def("sample", [](const GP& g, py::object t) { return sample_plan(g.pl, t); }, "t"_a,
           "The state at times t (s; scalar or (N,) array; clamped to [0, T]): angles, rates, accelerations (analytic:\n"
           "Newton on (u, Re Z, Im Z) and the exact rate equations; numeric: the joint polynomials and Eq. 3), torques\n"
           "(Eq. 1), u, v, w = arg Z and h = (v - v_mid) / v_half. Returns a Trajectory.")
      .def("__repr__", &general_plan_repr);
}

void bind_planner(py::module_& m) {
  using Peaks = ffplan::PlanPeaks<double>;
  py::class_<Peaks>(m, "Peaks", "Peak magnitudes over a maneuver (from uniform samples of the analytic state).")
      .def_property_readonly("q_dot", [](const Peaks& p) { return to_numpy(p.q_dot); }, "max |q1_dot|, |q2_dot|, rad/s")
      .def_property_readonly("theta0_dot", [](const Peaks& p) { return p.theta0_dot; }, "max |theta0_dot|, rad/s")
      .def_property_readonly("tau", [](const Peaks& p) { return to_numpy(p.tau); }, "max |tau_1|, |tau_2|, N m (Eq. 1)")
      .def("__repr__", [](const Peaks& p) {
        return "Peaks(q_dot=(" + fmt(p.q_dot(0)) + ", " + fmt(p.q_dot(1)) + "), theta0_dot=" + fmt(p.theta0_dot) +
               ", tau=(" + fmt(p.tau(0)) + ", " + fmt(p.tau(1)) + "))";
      });

  py::class_<Trajectory>(m, "Trajectory",
                         "A plan sampled at times t (Plan.sample): arrays with a leading N axis (dropped for a scalar t).\n"
                         "Attribute and mapping access: traj.theta or traj['theta']; keys(), as_dict().")
      .def_readonly("t", &Trajectory::t, "times, s (N,)")
      .def_readonly("theta", &Trajectory::theta, "absolute angles theta0, theta1, theta2, rad (N, 3)")
      .def_readonly("theta_dot", &Trajectory::theta_dot, "absolute rates, rad/s (N, 3)")
      .def_readonly("theta_ddot", &Trajectory::theta_ddot, "absolute accelerations, rad/s^2 (N, 3)")
      .def_readonly("q", &Trajectory::q, "relative joint angles q1 = theta1 - theta0, q2 = theta2 - theta1, rad (N, 2)")
      .def_readonly("q_dot", &Trajectory::q_dot, "joint rates, rad/s (N, 2)")
      .def_readonly("q_ddot", &Trajectory::q_ddot, "joint accelerations, rad/s^2 (N, 2)")
      .def_readonly("tau", &Trajectory::tau, "joint torques tau_1 (upper arm), tau_2 (forearm), N m (Eq. 1) (N, 2)")
      .def_readonly("u", &Trajectory::u, "u of Eq. 25a (Plan) or sum e_k theta_k (GeneralPlan), kg m^2 rad (N,)")
      .def_readonly("v", &Trajectory::v, "v = -du/dw (Eqs. 17c, 29); for a GeneralPlan v = |Z|^2, kg m^2 (N,)")
      .def_readonly("w", &Trajectory::w, "w = theta1 (Eq. 25c; Plan) or w = arg Z (GeneralPlan), rad (N,)")
      .def_readonly("h", &Trajectory::h,
                    "h = cos(theta1 - theta2) (Eq. 31; Plan) or (v - v_mid) / v_half over the annulus (GeneralPlan) (N,)")
      .def_static("keys", []() { return std::vector<std::string>(Trajectory::keys().begin(), Trajectory::keys().end()); },
                  "the field names, in order")
      .def("as_dict", &Trajectory::as_dict, "the fields as a dict of numpy arrays")
      .def("__getitem__", &Trajectory::get, "key"_a)
      .def("__contains__",
           [](const Trajectory&, const std::string& key) {
             for (const char* k : Trajectory::keys())
               if (key == k) return true;
             return false;
           },
           "key"_a)
      .def("__iter__", [](const Trajectory&) { return py::iter(py::list(py::cast(Trajectory::keys()))); })
      .def("__len__", [](const Trajectory&) { return Trajectory::keys().size(); })
      .def("__repr__", [](const Trajectory& tr) {
        return "Trajectory(" + std::to_string(py::array(tr.t).size()) + " samples; keys: t, theta, "
               "theta_dot, theta_ddot, q, q_dot, q_ddot, tau, u, v, w, h)";
      });

  py::class_<PlanD>(m, "Plan",
                    "A planned rest-to-rest maneuver of the CM-mounted arm (Section III.B): w = theta1 follows a quintic\n"
                    "rest-to-rest law w = f(t) (Eq. 17a), u = sum b_i w^i (Eq. 28) meets the end conditions (Eq. 30),\n"
                    "v = -du/dw, and the angles follow from the inverse transform (Eq. 26). Made by ffplan.plan().")
      .def_property_readonly("b", [](const PlanD& p) { return to_numpy(p.b.c, p.b.n); },
                             "coefficients b_0..b_n of u(w) = sum b_i w^i (Eq. 28; n = degree, degree + 1 entries;\n"
                             "b_0..b_3 from Eq. 30), w in rad")
      .def_property_readonly("shape", [](const PlanD& p) { return to_numpy(p.shape, p.n_shape); },
                             "the free coefficients e_0..e_{degree-4} (degree - 3 entries; e_0 = b_4 of Eq. 28): u(w) is\n"
                             "the cubic Hermite solution of Eq. 30 plus (w - w_in)^2 (w - w_fin)^2 sum_k e_k (w - w_mid)^k")
      .def_property_readonly("b4", &PlanD::b4, "the free coefficient b_4 of Eq. 28")
      .def_property_readonly("degree", &PlanD::degree, "degree of u(w) (4 for the paper's Eq. 28; up to 11)")
      .def_property_readonly("T", [](const PlanD& p) { return p.T; }, "duration, s")
      .def_property_readonly("theta_in", [](const PlanD& p) { return to_numpy(p.theta_in); }, "start angles, rad (3,)")
      .def_property_readonly("theta_fin", [](const PlanD& p) { return to_numpy(p.theta_fin); }, "goal angles, rad (3,)")
      .def_property_readonly("branch", [](const PlanD& p) { return p.branch.sign; },
                             "inverse branch (Eq. 26c): +1 when sin(theta2 - theta1) >= 0, -1 for the mirror pose")
      .def_property_readonly("turns", [](const PlanD& p) { return p.branch.turns; },
                             "whole turns of theta2 - theta1 on the branch (Eq. 26c)")
      .def_property_readonly("h_min", [](const PlanD& p) { return p.h_range.min; }, "exact min of h(w) on the path (Eqs. 31-33)")
      .def_property_readonly("h_max", [](const PlanD& p) { return p.h_range.max; }, "exact max of h(w) on the path (Eqs. 31-33)")
      .def_property_readonly("w_at_h_min", [](const PlanD& p) { return p.h_range.arg_min; }, "w = theta1 (rad) where h is smallest")
      .def_property_readonly("w_at_h_max", [](const PlanD& p) { return p.h_range.arg_max; }, "w = theta1 (rad) where h is largest")
      .def_property_readonly("h_in", [](const PlanD& p) { return p.h_s(0.0); }, "h at the start, cos(theta1 - theta2) (Eq. 31)")
      .def_property_readonly("h_fin", [](const PlanD& p) { return p.h_s(1.0); }, "h at the goal, cos(theta1 - theta2) (Eq. 31)")
      .def_property_readonly("margin", &PlanD::margin, "min over the path of 1 - |h(w)|: distance from Eq. 27's boundary")
      .def_property_readonly("alpha", [](const PlanD& p) {
        const double x[4] = {p.alpha.alpha0, p.alpha.alpha1, p.alpha.alpha2, p.alpha.alpha3};
        return to_numpy(x, 4); }, "alpha0..alpha3 of Eq. 22, kg m^2")
      .def_property_readonly("uvw_in", [](const PlanD& p) { return py::make_tuple(p.u_in, p.v_in, p.w_in); },
                             "(u, v, w) at the start (Eq. 25)")
      .def_property_readonly("uvw_fin", [](const PlanD& p) { return py::make_tuple(p.u_fin, p.v_fin, p.w_fin); },
                             "(u, v, w) at the goal (Eq. 25)")
      .def_property_readonly("params", [](const PlanD& p) { return p.params; }, "the SystemParams planned for")
      .def("peaks", [](const PlanD& p, int n_samples) {
             if (n_samples < 2) throw py::value_error("n_samples must be >= 2; got " + std::to_string(n_samples));
             return ffplan::peaks(p, n_samples); },
           "n_samples"_a = 2001, "Peak |q_dot|, |theta0_dot| and |tau| (Eq. 1) over n_samples uniform times on [0, T].")
      .def("sample", &sample_plan<PlanD>, "t"_a,
           "The analytic state at times t (s; scalar or (N,) array; clamped to [0, T]): angles, rates and\n"
           "accelerations (Eq. 26 with the chain rule through Eqs. 17a and 28), torques (Eq. 1), u, v, w, h.\n"
           "Returns a Trajectory.")
      .def("__repr__", &plan_repr);

  bind_general_plan(m);

  g_b4_default = py::float_(1.0).release().ptr();
  m.def("plan", &plan_dispatch, "params"_a, "theta_in"_a, "theta_fin"_a, "T"_a,
        py::arg_v("b4", py::reinterpret_borrow<py::object>(g_b4_default), "1.0"), "degree"_a = 4,
        "shape"_a = py::none(), "method"_a = "auto",
        "Plans the rest-to-rest maneuver from theta_in to theta_fin (absolute angles, rad) in T seconds.\n"
        "\n"
        "r0 = 0 (arm on the spacecraft CM; method 'auto' or 'analytic'): the polynomial u(w) of Eq. 28 (free\n"
        "coefficient b4) with the transform of Eq. 25; feasibility |h(w)| < 1 on the whole path (Eq. 27) is decided\n"
        "exactly (Eqs. 31-33). Returns a Plan.\n"
        "degree: of u(w), 4 (the paper's quartic) to 11; degree - 3 free coefficients, the first being b4.\n"
        "b4=None: choose the free coefficients by maximum margin: for degree 4 the b4 maximising min_w (1 - |h(w)|);\n"
        "for degree > 4 the largest weighted band |h| <= 1 - (1 - t) 4 s (1 - s) (s = (w - w_in) / (w_fin - w_in)),\n"
        "which the fixed end values never limit, so plan.margin may then be below the quartic's best.\n"
        "shape: all degree - 3 free coefficients (shape[0] is b4; the rest multiply (w - w_mid)^k bumps);\n"
        "with b4 given, degree > 4 and no shape, the coefficients are (b4, 0, ..., 0).\n"
        "\n"
        "r0 > 0 (any mount point): returns a GeneralPlan. method='analytic': the same scheme (Eqs. 17, 28-30) with\n"
        "the corrected Eq. 19 (u = sum e_k theta_k, v = |Z|^2, w = arg Z): v(w) inside the annulus is exact, the\n"
        "joint path comes from Newton continuation with fold and sheet checks. degree and shape as above; b4=None\n"
        "(degree 4 only) takes the b4 of maximum margin min (1 - |h|), h = (v - v_mid) / v_half, inside the\n"
        "fold-checked interval of b4_interval() (h is affine in b4, so the margin is concave and its maximiser is\n"
        "exact), at least 5 % of the interval's width from its ends, which are fold crossings; not simply the\n"
        "interval's midpoint, which can sit close to the annulus edge when the interval is lopsided (the midpoint is\n"
        "used only if the sampled fold check refuses the best-margin b4). method='numeric': the joint path\n"
        "q = quintic + Legendre shape terms with theta0(T) = theta0_fin by quadrature of Eq. 3 (any r0; takes no b4,\n"
        "degree or shape). method='auto' (default): analytic first; when it refuses the goal (HOutOfRange,\n"
        "SingularJacobian, GoalOnOtherSheet, Unreachable, ...) the numeric planner, and the plan says so\n"
        "(plan.method == 'numeric', plan.fallback gives the analytic refusal).\n"
        "\n"
        "Raises PlanningError (a ValueError; .code is an ErrorCode, the message the core's) when the goal cannot be\n"
        "planned (HOutOfRange for the given coefficients, Unreachable when no coefficients exist, ...); ValueError\n"
        "for bad arguments (including method not 'auto', 'analytic' or 'numeric').");
}

// ---------------------------------------------------------------------------------------------
// 7. verify (verify.hpp)
// ---------------------------------------------------------------------------------------------
std::string plan_type_message(py::handle obj) {
  return "plan must be a Plan or a GeneralPlan (made by ffplan.plan()); got " +
         std::string(py::str(py::type::of(obj).attr("__name__")));
}

void bind_verify(py::module_& m) {
  using AC = ffplan::AttitudeCheck;
  py::class_<AC>(m, "AttitudeCheck", "What CVODE found when integrating Eq. 4 along a plan's joint motion.")
      .def_readonly("max_error", &AC::max_error, "max |theta0(CVODE) - theta0(plan)| over the check times, rad")
      .def_readonly("final_error", &AC::final_error, "|theta0(CVODE) - theta0(plan)| at t = T, rad")
      .def_readonly("theta0_final", &AC::theta0_final, "CVODE's theta0(T), rad")
      .def_readonly("steps", &AC::steps, "CVODE steps")
      .def_readonly("rhs_evals", &AC::rhs_evals, "right-hand side evaluations")
      .def("__repr__", [](const AC& a) {
        return "AttitudeCheck(max_error=" + fmt(a.max_error, "%.3e") + ", final_error=" + fmt(a.final_error, "%.3e") +
               ", theta0_final=" + fmt(a.theta0_final, "%.10g") + ", steps=" + std::to_string(a.steps) +
               ", rhs_evals=" + std::to_string(a.rhs_evals) + ")";
      });

  m.def(
      "verify_attitude",
      [](const Params& p, py::object plan_obj, double rtol, double atol, int n_check, long max_steps) {
        ffplan::VerifyOptions opt;
        opt.rtol = rtol;
        opt.atol = atol;
        opt.n_check = n_check;
        opt.max_steps = max_steps;
        if (n_check < 2) throw py::value_error("n_check must be >= 2; got " + std::to_string(n_check));
        if (max_steps < 1) throw py::value_error("max_steps must be >= 1; got " + std::to_string(max_steps));
        ffplan::Result<AC> r;
        // Eq. 4 is integrated for `params`; the joint motion and theta0(t) are the plan's.
        if (py::isinstance<PlanD>(plan_obj)) {
          PlanD copy = plan_obj.cast<const PlanD&>();
          copy.params = p;
          py::gil_scoped_release release;
          r = ffplan::verify_attitude(copy, opt);
        } else if (py::isinstance<GeneralPlanPy>(plan_obj)) {
          GeneralPlanD copy = plan_obj.cast<const GeneralPlanPy&>().pl;
          copy.params = p;
          py::gil_scoped_release release;
          r = ffplan::verify_attitude(copy, opt);
        } else {
          throw py::type_error(plan_type_message(plan_obj));
        }
        return value_or_raise(r);
      },
      "params"_a, "plan"_a, "rtol"_a = 1e-10, "atol"_a = 1e-12, "n_check"_a = 1001, "max_steps"_a = 200000,
      "Independent check of a plan's attitude: SUNDIALS CVODE integrates the momentum constraint (Eq. 4),\n"
      "theta0_dot = -(D1 theta1_dot + D2 theta2_dot) / D0, for the system `params` (normally plan.params; another\n"
      "system measures model mismatch) along the plan's theta1(t), theta2(t), and compares with the plan's theta0(t)\n"
      "(Eq. 26a; for a GeneralPlan its Newton or quadrature theta0) at n_check uniform times. plan: a Plan or a\n"
      "GeneralPlan (any mount point). Returns an AttitudeCheck; FfplanError (ToleranceInvalid, SolverFailure).");
}

// ---------------------------------------------------------------------------------------------
// 8. reachability (reachability.hpp): CM mount, exact (no grid scan)
// ---------------------------------------------------------------------------------------------
using ActiveD = ffplan::ActiveConstraint<double>;
using IntervalD = ffplan::Interval<double>;
using ReachEndD = ffplan::ReachEnd<double>;
using ReachD = ffplan::Reachability<double>;
using AffineHD = ffplan::AffineH<double>;
using BoundsD = ffplan::B4Bounds<double>;

// None -> unbounded; otherwise a pair (lo, hi) of real numbers (+-inf allowed); order checked by the core.
BoundsD bounds_arg(py::handle obj, const char* name = "b4_bounds") {
  if (obj.is_none()) return BoundsD::unbounded();
  const std::string expected = "(2,) (a pair (lo, hi); None for no bound)";
  DArray a = as_float_array(obj, name, expected);
  if (a.ndim() != 1 || a.shape(0) != 2)
    throw py::value_error(std::string(name) + " must be None or a pair (lo, hi) of real numbers; got shape " + shape_str(a));
  return BoundsD{a.data()[0], a.data()[1]};
}

bool is_h_kind(ffplan::Active k) { return k == ffplan::Active::HUpper || k == ffplan::Active::HLower; }

std::string active_repr(const ActiveD& a) {
  std::string s = std::string("ActiveConstraint(kind='") + ffplan::to_string(a.kind) + "'";
  if (is_h_kind(a.kind)) s += ", w=" + fmt(a.w, "%.10g");
  return s + ")";
}

py::array_t<double> poly_numpy(const ffplan::PlanPoly<double>& p) { return to_numpy(p.c, p.n); }

/// What reachable_attitudes() returns for r0 > 0 (the core's GeneralReachability with lists).
struct GeneralReachPy {
  double lo = 0, hi = 0;
  ffplan::GeneralLimitAt<double> at_lo{}, at_hi{};
  py::list intervals, v_intervals;
  bool truncated = false;
  double scan_lo = 0, scan_hi = 0;
  int n_grid = 0;
};

py::object general_reach_py(const Params& p, const V3& th_in, double t1, double t2, const BoundsD& b) {
  ffplan::Result<ffplan::GeneralReachability<double>> r;
  {
    py::gil_scoped_release release;
    r = ffplan::reachable_attitudes_general(p, th_in, t1, t2, b);
  }
  const auto& R = value_or_raise(r);
  if (R.empty()) return py::none();
  GeneralReachPy out;
  int widest = 0;
  for (int i = 0; i < R.n; ++i) {
    out.intervals.append(py::cast(R.ok[i]));
    if (R.ok[i].hi - R.ok[i].lo > R.ok[widest].hi - R.ok[widest].lo) widest = i;
  }
  for (int i = 0; i < R.n_v; ++i) out.v_intervals.append(py::cast(R.v[i]));
  out.lo = R.ok[widest].lo;
  out.hi = R.ok[widest].hi;
  out.at_lo = R.ok[widest].at_lo;
  out.at_hi = R.ok[widest].at_hi;
  out.truncated = R.truncated;
  out.scan_lo = R.scan_lo;
  out.scan_hi = R.scan_hi;
  out.n_grid = R.n_grid;
  return py::cast(std::move(out));
}

void bind_reachability(py::module_& m) {
  py::class_<ActiveD>(m, "ActiveConstraint",
                      "A constraint that limits an interval end: kind 'h=+1' (arm stretched, theta2 - theta1 = 0) or\n"
                      "'h=-1' (arm folded, theta2 - theta1 = pi) at the path point w (Eq. 27 with equality), or\n"
                      "'b4_min' / 'b4_max' (the bound on b4 given); 'none' where no constraint was identified.")
      .def_property_readonly("kind", [](const ActiveD& a) { return std::string(ffplan::to_string(a.kind)); },
                             "'h=+1', 'h=-1', 'b4_min', 'b4_max' or 'none'")
      .def_property_readonly("w", [](const ActiveD& a) { return is_h_kind(a.kind) ? a.w : std::nan(""); },
                             "w = theta1 (rad) where h = +-1 is reached; nan for the b4 bounds")
      .def("__repr__", &active_repr);

  py::class_<IntervalD>(m, "Interval",
                        "An open interval (lo, hi) of feasible b4 (Eqs. 27, 31) with the constraint active at each end.")
      .def_readonly("lo", &IntervalD::lo, "lower limit (not itself feasible: the set is open)")
      .def_readonly("hi", &IntervalD::hi, "upper limit")
      .def_readonly("at_lo", &IntervalD::at_lo, "the ActiveConstraint at lo")
      .def_readonly("at_hi", &IntervalD::at_hi, "the ActiveConstraint at hi")
      .def("contains", [](const IntervalD& i, double x) { return i.contains(x); }, "x"_a,
           "lo < x < hi")
      .def("__repr__", [](const IntervalD& i) {
        return "Interval(lo=" + fmt(i.lo, "%.10g") + ", hi=" + fmt(i.hi, "%.10g") + ", at_lo=" + active_repr(i.at_lo) +
               ", at_hi=" + active_repr(i.at_hi) + ")";
      });

  py::class_<ReachEndD>(m, "ReachEnd",
                        "One end of the reachable attitude interval: the attitude, a b4 that (just) reaches it, and the\n"
                        "two constraints that meet there (lower and upper end of the b4 window).")
      .def_readonly("theta0", &ReachEndD::theta0, "theta0_fin at this end, rad")
      .def_readonly("b4", &ReachEndD::b4, "b4 (the first free coefficient for degree > 4) that reaches it")
      .def_readonly("lower", &ReachEndD::lower, "ActiveConstraint bounding b4 from below")
      .def_readonly("upper", &ReachEndD::upper, "ActiveConstraint bounding b4 from above")
      .def("__repr__", [](const ReachEndD& e) {
        return "ReachEnd(theta0=" + fmt(e.theta0, "%.10g") + ", b4=" + fmt(e.b4, "%.10g") + ", lower=" +
               active_repr(e.lower) + ", upper=" + active_repr(e.upper) + ")";
      });

  py::class_<ReachD>(m, "Reachability",
                     "The reachable final attitudes theta0_fin of one maneuver (open interval (lo, hi), rad) for given\n"
                     "start and final joint angles, and the single-segment physical bound (bound_lo, bound_hi).")
      .def_readonly("lo", &ReachD::lo, "smallest reachable theta0_fin (limit), rad")
      .def_readonly("hi", &ReachD::hi, "largest reachable theta0_fin (limit), rad")
      .def_readonly("at_lo", &ReachD::at_lo, "ReachEnd at lo")
      .def_readonly("at_hi", &ReachD::at_hi, "ReachEnd at hi")
      .def_readonly("bound_lo", &ReachD::bound_lo,
                    "physical bound of any single monotone segment in w (any degree of u(w)): u_fin - u_in =\n"
                    "-int v dw with |h| < 1 in Eq. 31; lower end, rad")
      .def_readonly("bound_hi", &ReachD::bound_hi, "upper end of the physical bound, rad")
      .def("__repr__", [](const ReachD& r) {
        return "Reachability(lo=" + fmt(r.lo, "%.10g") + ", hi=" + fmt(r.hi, "%.10g") + ", bound_lo=" +
               fmt(r.bound_lo, "%.10g") + ", bound_hi=" + fmt(r.bound_hi, "%.10g") + ")";
      });

  // General mount point (general_planner.hpp): the v-domain condition is exact, the fold / sheet checks sampled.
  using GLimD = ffplan::GeneralLimitAt<double>;
  using GB4D = ffplan::GeneralB4Interval<double>;
  using GRID = ffplan::GeneralReachInterval<double>;
  auto v_kind = [](ffplan::GeneralLimit k) { return k == ffplan::GeneralLimit::VMax || k == ffplan::GeneralLimit::VMin; };
  auto glim_repr = [v_kind](const GLimD& a) {
    std::string s = std::string("GeneralLimit(kind='") + ffplan::to_string(a.kind) + "'";
    if (v_kind(a.kind)) s += ", w=" + fmt(a.w, "%.10g");
    return s + ")";
  };
  py::class_<GLimD>(m, "GeneralLimit",
                    "What limits an end of a feasible set of the general-mount planner (r0 > 0): kind 'v=rho_max^2' or\n"
                    "'v=rho_min^2' (v = -du/dw reaches the annulus edge at the path point w = arg Z), 'fold' (the joint\n"
                    "path would cross a fold of the transform), 'other_sheet' (the continuation ends on another solution than\n"
                    "theta_fin), 'endpoint' (the goal itself is on a fold, on the other sheet, at |Z| = 0 or has arg Z = w_in),\n"
                    "'w_branch' (w_fin jumps by 2 pi), 'b4_min' / 'b4_max' (the bound on b4 given), 'solver' or 'none'.")
      .def_property_readonly("kind", [](const GLimD& a) { return std::string(ffplan::to_string(a.kind)); },
                             "'v=rho_max^2', 'v=rho_min^2', 'fold', 'other_sheet', 'endpoint', 'w_branch', 'b4_min', 'b4_max',\n"
                             "'solver' or 'none'")
      .def_property_readonly("w", [v_kind](const GLimD& a) { return v_kind(a.kind) ? a.w : std::nan(""); },
                             "w = arg Z (rad) where v reaches the annulus edge; nan for the other kinds")
      .def("__repr__", glim_repr);

  py::class_<GB4D>(m, "GeneralB4Interval",
                   "Feasible b4 of the general-mount planner (r0 > 0) for one goal: (lo, hi) the contiguous interval, around the\n"
                   "best of the sampled b4, whose plans pass the fold and sheet checks (ends refined by bisection);\n"
                   "(v_lo, v_hi) the exact open interval keeping v(w) inside the annulus (a necessary condition).")
      .def_readonly("lo", &GB4D::lo, "lower end of the fold-checked interval")
      .def_readonly("hi", &GB4D::hi, "upper end of the fold-checked interval")
      .def_readonly("at_lo", &GB4D::at_lo, "the GeneralLimit met just below lo")
      .def_readonly("at_hi", &GB4D::at_hi, "the GeneralLimit met just above hi")
      .def_readonly("v_lo", &GB4D::v_lo, "lower end of the exact v-domain interval")
      .def_readonly("v_hi", &GB4D::v_hi, "upper end of the exact v-domain interval")
      .def_readonly("v_at_lo", &GB4D::v_at_lo, "the GeneralLimit (v edge or b4 bound) at v_lo")
      .def_readonly("v_at_hi", &GB4D::v_at_hi, "the GeneralLimit at v_hi")
      .def_readonly("samples_ok", &GB4D::samples_ok, "how many of the sampled b4 of the v-domain interval passed")
      .def_readonly("samples", &GB4D::samples, "how many b4 of the v-domain interval were sampled")
      .def("contains", [](const GB4D& i, double x) { return i.contains(x); }, "x"_a, "lo < x < hi")
      .def("__repr__", [glim_repr](const GB4D& i) {
        return "GeneralB4Interval(lo=" + fmt(i.lo, "%.10g") + ", hi=" + fmt(i.hi, "%.10g") + ", at_lo=" + glim_repr(i.at_lo) +
               ", at_hi=" + glim_repr(i.at_hi) + ", v_lo=" + fmt(i.v_lo, "%.10g") + ", v_hi=" + fmt(i.v_hi, "%.10g") + ")";
      });

  py::class_<GRID>(m, "GeneralReachInterval",
                   "An open interval (lo, hi) of final attitudes theta0_fin (rad) of the general-mount planner, the\n"
                   "GeneralLimit met just outside each end, and a b4 that works at its midpoint.")
      .def_readonly("lo", &GRID::lo, "lower end, rad")
      .def_readonly("hi", &GRID::hi, "upper end, rad")
      .def_readonly("at_lo", &GRID::at_lo, "the GeneralLimit just below lo")
      .def_readonly("at_hi", &GRID::at_hi, "the GeneralLimit just above hi")
      .def_readonly("b4_mid", &GRID::b4_mid, "a b4 that plans the midpoint (v-domain midpoint for the v-only set)")
      .def("__repr__", [glim_repr](const GRID& i) {
        return "GeneralReachInterval(lo=" + fmt(i.lo, "%.10g") + ", hi=" + fmt(i.hi, "%.10g") + ", at_lo=" +
               glim_repr(i.at_lo) + ", at_hi=" + glim_repr(i.at_hi) + ")";
      });

  py::class_<GeneralReachPy>(m, "GeneralReachability",
                             "Reachable final attitudes theta0_fin (rad) of the general-mount planner (r0 > 0) for given start and\n"
                             "final joint angles. The set need not be an interval: `intervals` are the components that pass the\n"
                             "fold and sheet checks (an inner approximation: b4 and theta0_fin are sampled), `v_intervals` those\n"
                             "where some b4 keeps v in the annulus (exact per point; a necessary condition). lo, hi: the widest\n"
                             "checked component.")
      .def_readonly("lo", &GeneralReachPy::lo, "lower end of the widest checked component, rad")
      .def_readonly("hi", &GeneralReachPy::hi, "upper end of the widest checked component, rad")
      .def_readonly("at_lo", &GeneralReachPy::at_lo, "the GeneralLimit just below lo")
      .def_readonly("at_hi", &GeneralReachPy::at_hi, "the GeneralLimit just above hi")
      .def_readonly("intervals", &GeneralReachPy::intervals, "the fold / sheet-checked components, a list of GeneralReachInterval")
      .def_readonly("v_intervals", &GeneralReachPy::v_intervals,
                    "the v-domain components (necessary condition), a list of GeneralReachInterval")
      .def_readonly("truncated", &GeneralReachPy::truncated, "more components were found than are reported (4 per set)")
      .def_readonly("scan_lo", &GeneralReachPy::scan_lo, "the theta0_fin range scanned, lower end, rad")
      .def_readonly("scan_hi", &GeneralReachPy::scan_hi, "upper end of the scanned range, rad")
      .def_readonly("n_grid", &GeneralReachPy::n_grid, "number of grid points of the scan")
      .def("__repr__", [](const GeneralReachPy& r) {
        return "GeneralReachability(lo=" + fmt(r.lo, "%.10g") + ", hi=" + fmt(r.hi, "%.10g") + ", " +
               std::to_string(py::len(r.intervals)) + " checked and " + std::to_string(py::len(r.v_intervals)) +
               " v-domain components)";
      });

  py::class_<AffineHD>(m, "AffineH",
                       "h(s) of Eq. 31 as an affine function of (theta0_fin, b4) for fixed start and final joint angles:\n"
                       "h(s) = h0(s) + hx(s) theta0_fin + hb(s) b4, s = (w - w_in) / (w_fin - w_in) in [0, 1].\n"
                       "Polynomials as coefficient arrays in increasing powers of s.")
      .def_property_readonly("h0", [](const AffineHD& a) { return poly_numpy(a.h0); }, "h with theta0_fin = 0, b4 = 0")
      .def_property_readonly("hx", [](const AffineHD& a) { return poly_numpy(a.hx); }, "d h / d theta0_fin, 1/rad")
      .def_property_readonly("hb", [](const AffineHD& a) { return poly_numpy(a.hb); }, "d h / d b4")
      .def_readonly("w_in", &AffineHD::w_in, "w = theta1 at the start, rad (Eq. 25c)")
      .def_readonly("w_fin", &AffineHD::w_fin, "w at the goal, rad")
      .def_readonly("u_in", &AffineHD::u_in, "u at the start (Eq. 25a)")
      .def_readonly("u_fin0", &AffineHD::u_fin0, "u at the goal with theta0_fin = 0 (u_fin = alpha0 theta0_fin + u_fin0)")
      .def_property_readonly("alpha", [](const AffineHD& a) {
        const double x[4] = {a.alpha.alpha0, a.alpha.alpha1, a.alpha.alpha2, a.alpha.alpha3};
        return to_numpy(x, 4); }, "alpha0..alpha3 of Eq. 22, kg m^2")
      .def("__call__",
           [](const AffineHD& a, py::object s_obj, double theta0_fin, double b4) -> py::object {
             const Values s = as_values(s_obj, "s");
             auto eval = [&](py::ssize_t i) {
               const double x = s.at(i);
               return a.h0(x) + a.hx(x) * theta0_fin + a.hb(x) * b4;
             };
             if (s.single) return py::float_(eval(0));
             py::array_t<double> out(s.n);
             for (py::ssize_t i = 0; i < s.n; ++i) out.mutable_data()[i] = eval(i);
             return std::move(out);
           },
           "s"_a, "theta0_fin"_a, "b4"_a, "h(s) (Eq. 31) at s (scalar or (N,)) for the given theta0_fin (rad) and b4");

  m.def(
      "affine_h",
      [](const Params& p, py::object theta_in_obj, py::object t1_obj, py::object t2_obj) {
        const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
        const double t1 = scalar_arg(t1_obj, "theta1_fin"), t2 = scalar_arg(t2_obj, "theta2_fin");
        return value_or_raise(ffplan::affine_h(p, th_in, t1, t2));  // Eqs. 25, 30, 31
      },
      "params"_a, "theta_in"_a, "theta1_fin"_a, "theta2_fin"_a,
      "h(s) of Eq. 31 as an affine function of theta0_fin and b4 (Eq. 30 solved for the quartic of Eq. 28),\n"
      "for start angles theta_in (rad) and final joint angles theta1_fin, theta2_fin (rad). Returns an AffineH.\n"
      "Raises FfplanError for the planner's input errors (MountNotAtCM, JointDoesNotMove, ...).");

  m.def(
      "b4_interval",
      [](const Params& p, py::object theta_in_obj, py::object theta_fin_obj, py::object bounds_obj) -> py::object {
        const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
        const V3 th_fin = vec3_arg(theta_fin_obj, "theta_fin");
        const BoundsD b = bounds_arg(bounds_obj);
        if (!cm_mount(p)) {
          ffplan::Result<ffplan::GeneralB4Interval<double>> r;
          {
            py::gil_scoped_release release;
            r = ffplan::b4_interval_general(p, th_in, th_fin, b);
          }
          const auto& iv = value_or_raise(r);
          if (iv.empty) return py::none();
          return py::cast(iv);
        }
        const IntervalD iv = value_or_raise(ffplan::b4_interval(p, th_in, th_fin, b));  // Eqs. 27, 31
        if (iv.empty) return py::none();
        return py::cast(iv);
      },
      "params"_a, "theta_in"_a, "theta_fin"_a, "b4_bounds"_a = py::none(),
      "The open interval of b4 for which the quartic u(w) of Eq. 28 gives a feasible plan of this goal.\n"
      "b4_bounds: None (unbounded) or (lo, hi).\n"
      "r0 = 0: |h(w)| < 1 on the whole path (Eq. 27, h of Eq. 31), decided exactly (h is affine in b4; the ends\n"
      "are extremes of rational functions, from polynomial roots). Returns an Interval, or None when no b4 works.\n"
      "r0 > 0: v(w) inside the annulus, exactly (v_lo, v_hi), and the fold / sheet checks of the joint path, by\n"
      "planning at 33 b4 of that interval and bisecting the ends of the longest passing run (lo, hi). Returns a\n"
      "GeneralB4Interval, or None when no sampled b4 passes (the v-domain interval must then be bounded: give\n"
      "b4_bounds otherwise). Raises FfplanError (BoundsInvalid, MountNotAtCM, JointDoesNotMove, ...).");

  m.def(
      "reachable_attitudes",
      [](const Params& p, py::object theta_in_obj, py::object t1_obj, py::object t2_obj, py::object bounds_obj,
         py::object degree_obj) -> py::object {
        const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
        const double t1 = scalar_arg(t1_obj, "theta1_fin"), t2 = scalar_arg(t2_obj, "theta2_fin");
        const BoundsD b = bounds_arg(bounds_obj);
        const int degree = degree_arg(degree_obj);
        if (!cm_mount(p)) {
          if (degree != 4)
            throw py::value_error("degree > 4 (reachability of u(w) with more free coefficients) is only available for "
                                  "the CM mount (r0 = 0); for r0 > 0 use degree 4");
          return general_reach_py(p, th_in, t1, t2, b);
        }
        ffplan::Result<ReachD> r;
        {
          py::gil_scoped_release release;
          r = ffplan::reachable_attitudes_degree(p, th_in, t1, t2, degree, b);
        }
        const ReachD& R = value_or_raise(r);
        if (R.empty) return py::none();
        return py::cast(R);
      },
      "params"_a, "theta_in"_a, "theta1_fin"_a, "theta2_fin"_a, "b4_bounds"_a = py::make_tuple(-100.0, 100.0),
      "degree"_a = 4,
      "The interval of final spacecraft attitudes theta0_fin (rad) reachable from theta_in (rad) with final\n"
      "joint angles theta1_fin, theta2_fin (rad) by a plan with u(w) of the given degree (4: the paper's Eq. 28;\n"
      "up to 11), |h(w)| < 1 on the whole path (Eq. 27, h of Eq. 31) and b4 within b4_bounds (default (-100, 100), the\n"
      "scan range of Section IV; None: unbounded). Exact: for degree 4 by bisection on the concave width of the\n"
      "b4 interval, for higher degrees by a semi-infinite LP (exchange method). Returns a Reachability (with\n"
      "the active constraints at each end and the single-segment physical bound), or None when empty.\n"
      "r0 > 0 (degree 4 only): the general-mount planner; the set need not be an interval. The v-domain condition\n"
      "(v(w) in the annulus) is decided exactly at 384 theta0_fin spanning every |w_fin - w_in| <= pi, the fold /\n"
      "sheet checks by planning at a few b4 of each v-slice; component ends by bisection. Returns a\n"
      "GeneralReachability (both sets, the limit at every end), or None when no component passes the checks.\n"
      "Raises FfplanError (BoundsInvalid, MountNotAtCM, JointDoesNotMove, SolverFailure, ...).");

  m.def(
      "max_margin_b4",
      [](const Params& p, py::object theta_in_obj, py::object theta_fin_obj, py::object bounds_obj) {
        const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
        const V3 th_fin = vec3_arg(theta_fin_obj, "theta_fin");
        const BoundsD b = bounds_arg(bounds_obj);
        const auto r = ffplan::max_margin_b4(p, th_in, th_fin, b);
        if (!r) raise_core(g_planning_error, r.code(), r.message());
        return py::make_tuple(r.value.b4, r.value.margin);
      },
      "params"_a, "theta_in"_a, "theta_fin"_a, "b4_bounds"_a = py::none(),
      "The b4 of the quartic u(w) (Eq. 28) that maximises the margin min_w (1 - |h(w)|) (Eqs. 27, 31) for this\n"
      "goal, within b4_bounds (None: unbounded). Returns (b4, margin). Raises PlanningError (Unreachable when\n"
      "no b4 keeps |h| < 1; the planner's input errors otherwise).");

  m.def(
      "max_margin_shape",
      [](const Params& p, py::object theta_in_obj, py::object theta_fin_obj, py::object degree_obj,
         py::object bounds_obj) {
        const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
        const V3 th_fin = vec3_arg(theta_fin_obj, "theta_fin");
        const int degree = degree_arg(degree_obj);
        const BoundsD b = bounds_arg(bounds_obj);
        ffplan::Result<ffplan::ShapeChoice<double>> r;
        {
          py::gil_scoped_release release;
          r = ffplan::max_margin_shape(p, th_in, th_fin, degree, b);
        }
        if (!r) raise_core(g_planning_error, r.code(), r.message());
        return py::make_tuple(to_numpy(r.value.e, r.value.n_shape), r.value.margin);
      },
      "params"_a, "theta_in"_a, "theta_fin"_a, "degree"_a = 5, "b4_bounds"_a = py::none(),
      "The degree - 3 free coefficients of u(w) (Eq. 28 raised to the given degree, 4..11; shape[0] is b4) that\n"
      "maximise the margin (Eqs. 27, 31), b4 within b4_bounds: for degree 4 min_w (1 - |h(w)|); above, the weighted\n"
      "band |h| <= 1 - (1 - t) 4 s (1 - s) of an exchange-method LP. Returns (shape, margin) with the plain margin\n"
      "min_w (1 - |h(w)|) of that shape; pass shape to plan(..., degree=degree, shape=shape). Raises PlanningError (Unreachable, SolverFailure, ...).");
}

// ---------------------------------------------------------------------------------------------
// 9. simulate (simulate.hpp): forward simulation of the feed-forward torques (ffplan::verify)
// ---------------------------------------------------------------------------------------------
/// What simulate() returns: numpy arrays and the error summary.
struct SimulationPy {
  py::object t, theta, theta_full, theta_plan, tau, cm_full;
  double max_tracking_error = 0, final_attitude_error = 0, max_tracking_error_full = 0,
         final_attitude_error_full = 0, max_model_difference = 0, max_cm_drift = 0;
  long steps = 0, steps_full = 0;
};

template <int K>
py::array_t<double> rows_numpy(const std::vector<Eigen::Matrix<double, K, 1>>& x) {
  py::array_t<double> out(std::vector<py::ssize_t>{static_cast<py::ssize_t>(x.size()), K});
  double* o = out.mutable_data();
  for (size_t i = 0; i < x.size(); ++i)
    for (int j = 0; j < K; ++j) o[K * i + j] = x[i](j);
  return out;
}

bool same_params(const Params& a, const Params& b) { return a.m == b.m && a.I == b.I && a.l == b.l && a.r == b.r; }

void bind_simulate(py::module_& m) {
  using S = SimulationPy;
  py::class_<S>(m, "Simulation",
                "A forward simulation of a plan's feed-forward torques (Eq. 1) by CVODE, from rest at theta_in, with\n"
                "the reduced model (Eq. 1 + Eq. 3) and the full three-body model. Arrays over the N output times.")
      .def_readonly("t", &S::t, "times, s (N,)")
      .def_readonly("theta", &S::theta, "absolute angles of the reduced model (Eq. 1 + Eq. 3), rad (N, 3)")
      .def_readonly("theta_full", &S::theta_full,
                    "absolute angles of the full three-body model (from body positions, no Appendix A), rad (N, 3);\n"
                    "shape (0, 3) with full_model=False")
      .def_readonly("theta_plan", &S::theta_plan, "the plan's angles at the same times (Eq. 26), rad (N, 3)")
      .def_readonly("tau", &S::tau, "the applied feed-forward torques tau_1, tau_2 (Eq. 1, planning model), N m (N, 2)")
      .def_readonly("cm_full", &S::cm_full, "system CM of the full model, m (N, 2) (stays at the origin)")
      .def_readonly("max_tracking_error", &S::max_tracking_error,
                    "max over t of max_j |q_j(sim) - q_j(plan)| (reduced model), rad")
      .def_readonly("final_attitude_error", &S::final_attitude_error, "|theta0(T) - theta0_fin| (reduced model), rad")
      .def_readonly("max_tracking_error_full", &S::max_tracking_error_full, "the same for the full model, rad (nan if not run)")
      .def_readonly("final_attitude_error_full", &S::final_attitude_error_full, "full model, rad (nan if not run)")
      .def_readonly("max_model_difference", &S::max_model_difference,
                    "max |theta(reduced) - theta(full)|_inf, rad (nan if the full model was not run)")
      .def_readonly("max_cm_drift", &S::max_cm_drift, "max |system CM| of the full model, m (nan if not run)")
      .def_readonly("steps", &S::steps, "CVODE steps, reduced model")
      .def_readonly("steps_full", &S::steps_full, "CVODE steps, full model (0 if not run)")
      .def("__repr__", [](const S& s) {
        return "Simulation(" + std::to_string(py::array(s.t).size()) + " samples, max_tracking_error=" +
               fmt(s.max_tracking_error, "%.3e") + ", final_attitude_error=" + fmt(s.final_attitude_error, "%.3e") +
               ", max_model_difference=" + fmt(s.max_model_difference, "%.3e") + ")";
      });

  m.def(
      "simulate",
      [](const Params& p, py::object plan_obj, py::object true_obj, double rtol, double atol, int n_out, bool full_model,
         long max_steps) {
        const bool is_cm_plan = py::isinstance<PlanD>(plan_obj);
        if (!is_cm_plan && !py::isinstance<GeneralPlanPy>(plan_obj)) throw py::type_error(plan_type_message(plan_obj));
        const Params& plan_params =
            is_cm_plan ? plan_obj.cast<const PlanD&>().params : plan_obj.cast<const GeneralPlanPy&>().pl.params;
        if (!same_params(p, plan_params))
          throw py::value_error(
              "params must be the SystemParams the plan was made for (plan.params): the feed-forward torques are the "
              "plan's; pass the simulated system as true_params");
        if (!true_obj.is_none() && !py::isinstance<Params>(true_obj))
          throw py::type_error("true_params must be a SystemParams or None; got " +
                               std::string(py::str(py::type::of(true_obj).attr("__name__"))));
        const Params tp = true_obj.is_none() ? p : true_obj.cast<Params>();
        if (n_out < 2) throw py::value_error("n_out must be >= 2; got " + std::to_string(n_out));
        if (max_steps < 1) throw py::value_error("max_steps must be >= 1; got " + std::to_string(max_steps));
        ffplan::SimOptions opt;
        opt.rtol = rtol;
        opt.atol = atol;
        opt.n_out = n_out;
        opt.full_model = full_model;
        opt.max_steps = max_steps;
        ffplan::Result<ffplan::Simulation> r;
        if (is_cm_plan) {
          const PlanD& pl = plan_obj.cast<const PlanD&>();
          py::gil_scoped_release release;
          r = ffplan::simulate(pl, tp, opt);
        } else {
          const GeneralPlanD& pl = plan_obj.cast<const GeneralPlanPy&>().pl;
          py::gil_scoped_release release;
          r = ffplan::simulate(pl, tp, opt);
        }
        const ffplan::Simulation& sim = value_or_raise(r);
        const double nan = std::nan("");
        SimulationPy out;
        out.t = to_numpy(sim.t.data(), static_cast<py::ssize_t>(sim.t.size()));
        out.theta = rows_numpy<3>(sim.theta);
        out.theta_full = rows_numpy<3>(sim.theta_full);
        out.theta_plan = rows_numpy<3>(sim.theta_plan);
        out.tau = rows_numpy<2>(sim.tau);
        out.cm_full = rows_numpy<2>(sim.cm_full);
        out.max_tracking_error = sim.max_tracking_error;
        out.final_attitude_error = sim.final_attitude_error;
        out.max_tracking_error_full = full_model ? sim.max_tracking_error_full : nan;
        out.final_attitude_error_full = full_model ? sim.final_attitude_error_full : nan;
        out.max_model_difference = full_model ? sim.max_model_difference : nan;
        out.max_cm_drift = full_model ? sim.max_cm_drift : nan;
        out.steps = sim.steps;
        out.steps_full = sim.steps_full;
        return out;
      },
      "params"_a, "plan"_a, "true_params"_a = py::none(), "rtol"_a = 1e-10, "atol"_a = 1e-12, "n_out"_a = 501,
      "full_model"_a = true, "max_steps"_a = 500000,
      "Forward simulation: applies the plan's feed-forward joint torques (Eq. 1, computed with params =\n"
      "plan.params) from rest at theta_in to the system true_params (None: params; differ for sensitivity\n"
      "studies) and integrates with SUNDIALS CVODE the reduced dynamics H(q) q_ddot + C q_dot = tau (Eq. 1,\n"
      "App. A) with theta0 from zero momentum (Eq. 3), and, if full_model, the full three-body equations of\n"
      "motion written from the bodies' positions. n_out uniform output times on [0, T]. plan: a Plan or a\n"
      "GeneralPlan (any mount point). Returns a Simulation.\n"
      "Raises ValueError (params not the plan's, n_out < 2), TypeError (plan of another type) or FfplanError\n"
      "(ToleranceInvalid, SolverFailure).");
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "ffplan._core: bindings of the ffplan C++ core (Papadopoulos & Nanos, 'On Configuration Planning for\n"
      "Free-floating Space Robots'). Radians and seconds; numpy arrays in and out.";
  m.attr("__version__") = FFPLAN_VERSION_STRING;

  // 1. errors
  {
    py::list members;
    for (int c = 0; c < 256; ++c) {
      const char* name = ffplan::to_string(static_cast<ErrorCode>(c));
      if (std::string(name) == "Unknown") break;
      members.append(py::make_tuple(name, name));
    }
    py::object ec = py::module_::import("enum").attr("StrEnum")("ErrorCode", members, "module"_a = "ffplan");
    ec.attr("__doc__") =
        "Every way an ffplan core call can fail (ffplan::ErrorCode, in the core's order). A str enum: the value is\n"
        "the name, so e.code == 'HOutOfRange' and e.code is ErrorCode.HOutOfRange both hold.";
    g_error_code_enum = ec.release().ptr();
    m.attr("ErrorCode") = py::reinterpret_borrow<py::object>(g_error_code_enum);

    py::dict d1;
    d1["__doc__"] = "An ffplan core call failed; .code is the ErrorCode. A ValueError.";
    d1["code"] = py::none();
    g_ffplan_error = PyErr_NewException("ffplan.FfplanError", PyExc_ValueError, d1.ptr());
    py::dict d2;
    d2["__doc__"] = "ffplan.plan() cannot plan this goal; .code is the ErrorCode (e.g. HOutOfRange). A ValueError.";
    g_planning_error = PyErr_NewException("ffplan.PlanningError", g_ffplan_error, d2.ptr());
    m.attr("FfplanError") = py::reinterpret_borrow<py::object>(g_ffplan_error);
    m.attr("PlanningError") = py::reinterpret_borrow<py::object>(g_planning_error);
  }
  bind_params(m);
  bind_dynamics(m);
  bind_transform(m);
  bind_planner(m);
  bind_verify(m);
  bind_reachability(m);
  bind_simulate(m);
  bind_limits(m);
}
