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
//   5. transform    (transform.hpp)   cm_coefficients, transform_forward, transform_inverse
//   6. planner      (planner.hpp)     Plan, Peaks, Trajectory, plan
//   7. verify       (verify.hpp)      AttitudeCheck, verify_attitude
//   8. (reachability.hpp: to be added by the lead; see bind_reachability below)
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <vector>

#include <ffplan/ffplan.hpp>
#include <ffplan/verify.hpp>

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
// 5. transform (transform.hpp): CM mount, r0 = 0
// ---------------------------------------------------------------------------------------------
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
      [](const Params& p, py::object theta_obj) -> py::object {
        const Rows th = as_rows(theta_obj, "theta", 3);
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
      "params"_a, "theta"_a,
      "(u, v, w) of Eq. 25 (CM mount, r0 = 0), mapping Eq. 5 to du + v dw = 0 (Eq. 7).\n"
      "theta: absolute angles, rad, shape (3,) or (N, 3). Returns three floats or three (N,) arrays.\n"
      "Raises FfplanError for r0 != 0 (MountNotAtCM) or non-finite angles.");

  m.def(
      "transform_inverse",
      [](const Params& p, py::object u_obj, py::object v_obj, py::object w_obj, int branch, int turns) {
        const Values u = as_values(u_obj, "u"), v = as_values(v_obj, "v"), w = as_values(w_obj, "w");
        const Batch b = common_batch({{"u", bs(u)}, {"v", bs(v)}, {"w", bs(w)}});
        if (branch != 1 && branch != -1) raise_core(g_ffplan_error, ErrorCode::BranchInvalid, "branch must be +1 or -1");
        auto out = make_out(b, {3});
        for (py::ssize_t i = 0; i < b.n; ++i) {
          const V3 th =
              value_or_raise(ffplan::transform_inverse(p, u.at(i), v.at(i), w.at(i), ffplan::Branch{branch, turns}));  // Eq. 26
          for (int j = 0; j < 3; ++j) out.mutable_data()[3 * i + j] = th(j);
        }
        return out;
      },
      "params"_a, "u"_a, "v"_a, "w"_a, "branch"_a = 1, "turns"_a = 0,
      "Absolute angles from (u, v, w) by Eq. 26 on the given branch: theta2 - theta1 = branch * arccos(h) + 2 pi turns,\n"
      "h = (v - alpha1) / (2 alpha3) (Eq. 31). u, v, w: scalars or (N,) arrays. Returns shape (3,) or (N, 3), rad.\n"
      "Raises FfplanError (InverseOutOfDomain) where |h| > 1 (Eq. 27 violated).");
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

Trajectory sample_plan(const PlanD& pl, py::object t_obj) {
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

PlanD plan_or_raise(const Params& p, py::object theta_in_obj, py::object theta_fin_obj, py::object T_obj,
                    py::object b4_obj) {
  const V3 th_in = vec3_arg(theta_in_obj, "theta_in");
  const V3 th_fin = vec3_arg(theta_fin_obj, "theta_fin");
  const double T = scalar_arg(T_obj, "T");
  const double b4 = scalar_arg(b4_obj, "b4");
  const auto r = ffplan::plan(p, th_in, th_fin, T, b4);  // Eqs. 28-31
  if (!r) {
    std::string msg = r.message();
    if (r.code() == ErrorCode::HOutOfRange) {
      const auto& hr = r.value.h_range;
      const double deg = 180.0 / ffplan::pi<double>();
      msg += "; on this path h ranges over [" + fmt(hr.min, "%.6f") + ", " + fmt(hr.max, "%.6f") +
             "] (min at w = theta1 = " + fmt(hr.arg_min * deg, "%.4g") + " deg, max at w = theta1 = " +
             fmt(hr.arg_max * deg, "%.4g") + " deg), but Eq. 27 needs -1 < h < 1";
    }
    raise_core(g_planning_error, r.code(), msg);
  }
  return r.value;
}

std::string plan_repr(const PlanD& pl) {
  std::string s = "Plan(T=" + fmt(pl.T) + ", theta_in=" + tuple_str(pl.theta_in) + ", theta_fin=" + tuple_str(pl.theta_fin) +
                  ", b4=" + fmt(pl.b4()) + ", h=[" + fmt(pl.h_range.min, "%.6f") + ", " + fmt(pl.h_range.max, "%.6f") +
                  "], branch=" + std::to_string(pl.branch.sign) + ")";
  return s;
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
      .def_readonly("u", &Trajectory::u, "u of Eq. 25a, kg m^2 rad (N,)")
      .def_readonly("v", &Trajectory::v, "v = -du/dw (Eqs. 17c, 29), kg m^2 (N,)")
      .def_readonly("w", &Trajectory::w, "w = theta1 (Eq. 25c), rad (N,)")
      .def_readonly("h", &Trajectory::h, "h = cos(theta1 - theta2) (Eq. 31) (N,)")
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
                             "coefficients b_0..b_4 of u(w) = sum b_i w^i (Eq. 28; b_0..b_3 from Eq. 30, b_4 free), w in rad")
      .def_property_readonly("b4", &PlanD::b4, "the free coefficient b_4 of Eq. 28")
      .def_property_readonly("degree", &PlanD::degree, "degree of u(w) (4 for the paper's Eq. 28)")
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
      .def("sample", &sample_plan, "t"_a,
           "The analytic state at times t (s; scalar or (N,) array; clamped to [0, T]): angles, rates and\n"
           "accelerations (Eq. 26 with the chain rule through Eqs. 17a and 28), torques (Eq. 1), u, v, w, h.\n"
           "Returns a Trajectory.")
      .def("__repr__", &plan_repr);

  m.def("plan", &plan_or_raise, "params"_a, "theta_in"_a, "theta_fin"_a, "T"_a, "b4"_a = 1.0,
        "Plans the rest-to-rest maneuver from theta_in to theta_fin (absolute angles, rad) in T seconds with the\n"
        "quartic u(w) of Eq. 28 (free coefficient b4), for the arm mounted on the spacecraft CM (r0 = 0).\n"
        "Feasibility |h(w)| < 1 on the whole path (Eq. 27) is decided exactly (Eqs. 31-33).\n"
        "Raises PlanningError (a ValueError; .code is an ErrorCode) when the goal cannot be planned.");
}

// ---------------------------------------------------------------------------------------------
// 7. verify (verify.hpp)
// ---------------------------------------------------------------------------------------------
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
      [](const Params& p, const PlanD& pl, double rtol, double atol, int n_check, long max_steps) {
        PlanD copy = pl;
        copy.params = p;  // Eq. 4 is integrated for `params`; the joint motion and theta0(t) are the plan's
        ffplan::VerifyOptions opt;
        opt.rtol = rtol;
        opt.atol = atol;
        opt.n_check = n_check;
        opt.max_steps = max_steps;
        if (n_check < 2) throw py::value_error("n_check must be >= 2; got " + std::to_string(n_check));
        if (max_steps < 1) throw py::value_error("max_steps must be >= 1; got " + std::to_string(max_steps));
        ffplan::Result<AC> r;
        {
          py::gil_scoped_release release;
          r = ffplan::verify_attitude(copy, opt);
        }
        return value_or_raise(r);
      },
      "params"_a, "plan"_a, "rtol"_a = 1e-10, "atol"_a = 1e-12, "n_check"_a = 1001, "max_steps"_a = 200000,
      "Independent check of a plan's attitude: SUNDIALS CVODE integrates the momentum constraint (Eq. 4),\n"
      "theta0_dot = -(D1 theta1_dot + D2 theta2_dot) / D0, for the system `params` (normally plan.params; another\n"
      "system measures model mismatch) along the plan's theta1(t), theta2(t), and compares with the plan's theta0(t)\n"
      "(Eq. 26a) at n_check uniform times. Returns an AttitudeCheck; FfplanError (ToleranceInvalid, SolverFailure).");
}

// ---------------------------------------------------------------------------------------------
// 8. reachability (reachability.hpp): not bound yet. Add `void bind_reachability(py::module_&)` here,
//    call it from PYBIND11_MODULE below, and list the new names in python/ffplan/_core.pyi.
// ---------------------------------------------------------------------------------------------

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
}
