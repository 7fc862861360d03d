// ffplan._core: what every bind_*.cpp shares: conversions between numpy and fixed-size Eigen types,
// the exceptions raised from core Status codes, and the Python-side types shared by several files.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <string>
#include <utility>
#include <vector>
#include <cstdio>
#include <ffplan/ffplan.hpp>
#include <ffplan/reachability.hpp>
#include <ffplan/simulate.hpp>
#include <ffplan/verify.hpp>
namespace py = pybind11;
using namespace pybind11::literals;

namespace ffplan_py {

// ---------------------------------------------------------------------------------------------
// 0. typed handles (docs): arguments taken as py::object, because the helpers below convert them with one clear
// error, accept any object exactly like py::object but show a real type in the runtime signature (help(),
// Sphinx), e.g. `theta_in: numpy.typing.ArrayLike`, `limits: ffplan.Limits | None`. Keep _core.pyi alike.
// ---------------------------------------------------------------------------------------------
inline int accept_any(PyObject*) { return 1; }

template <class Tag>
class Typed : public py::object {
  PYBIND11_OBJECT_DEFAULT(Typed, object, accept_any)
};

#define FFPLAN_PY_TYPED(Name, text) \
  struct Name##Tag { static constexpr char name[] = text; }; \
  using Name = Typed<Name##Tag>;
FFPLAN_PY_TYPED(ArrayLike, "numpy.typing.ArrayLike")
FFPLAN_PY_TYPED(OptArrayLike, "numpy.typing.ArrayLike | None")
FFPLAN_PY_TYPED(Int, "int")
FFPLAN_PY_TYPED(Float, "float")
FFPLAN_PY_TYPED(OptFloat, "float | None")
FFPLAN_PY_TYPED(OptInt, "int | None")
FFPLAN_PY_TYPED(OptPairLike, "tuple[float, float] | None")
FFPLAN_PY_TYPED(OptParams, "ffplan.SystemParams | None")
FFPLAN_PY_TYPED(OptLimits, "ffplan.Limits | None")
FFPLAN_PY_TYPED(OptRanges, "tuple[tuple[float, float], tuple[float, float]] | None")
FFPLAN_PY_TYPED(PlanArg, "ffplan.Plan")
FFPLAN_PY_TYPED(MethodName, "typing.Literal['auto', 'analytic', 'numeric']")
FFPLAN_PY_TYPED(PlanLike, "ffplan.Plan | ffplan.GeneralPlan | ffplan.Maneuver | ffplan.RetimedPlan | ffplan.RetimedManeuver")
FFPLAN_PY_TYPED(OptPlanLike, "ffplan.Plan | ffplan.GeneralPlan | ffplan.Maneuver | ffplan.RetimedPlan | ffplan.RetimedManeuver | None")
FFPLAN_PY_TYPED(ParamsOrPlanLike, "ffplan.SystemParams | ffplan.Plan | ffplan.GeneralPlan | ffplan.Maneuver | ffplan.RetimedPlan | ffplan.RetimedManeuver")
// return types
FFPLAN_PY_TYPED(FloatOrArray, "float | numpy.typing.NDArray[numpy.float64]")
FFPLAN_PY_TYPED(FloatArray, "numpy.typing.NDArray[numpy.float64]")
FFPLAN_PY_TYPED(UvwResult, "tuple[float, float, float] | tuple[numpy.typing.NDArray[numpy.float64], "
                           "numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]")
FFPLAN_PY_TYPED(PlanResult, "ffplan.Plan | ffplan.GeneralPlan")
FFPLAN_PY_TYPED(ManeuverResult, "ffplan.Maneuver")
FFPLAN_PY_TYPED(PlanOrManeuver, "ffplan.Plan | ffplan.Maneuver")
FFPLAN_PY_TYPED(RetimeResult, "ffplan.RetimedPlan | ffplan.RetimedManeuver")
FFPLAN_PY_TYPED(B4Result, "ffplan.Interval | ffplan.GeneralB4Interval | None")
FFPLAN_PY_TYPED(ReachResult, "ffplan.Reachability | ffplan.GeneralReachability | None")
#undef FFPLAN_PY_TYPED

}  // namespace ffplan_py

namespace pybind11::detail {
template <class Tag>
struct handle_type_name<ffplan_py::Typed<Tag>> {
  static constexpr auto name = const_name(Tag::name);
};
}  // namespace pybind11::detail

namespace ffplan_py {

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
inline PyObject* g_error_code_enum = nullptr;  // ffplan.ErrorCode (enum.StrEnum)
inline PyObject* g_ffplan_error = nullptr;     // ffplan.FfplanError(ValueError)
inline PyObject* g_planning_error = nullptr;   // ffplan.PlanningError(FfplanError)

inline py::object error_code_member(ErrorCode c) {
  return py::reinterpret_borrow<py::object>(g_error_code_enum).attr(ffplan::to_string(c));
}

inline PyObject* g_error_category_enum = nullptr;  // ffplan.ErrorCategory (enum.StrEnum)

inline py::object error_category_member(ffplan::ErrorCategory c) {
  if (c == ffplan::ErrorCategory::None) return py::none();  // ErrorCode.Ok has no category
  return py::reinterpret_borrow<py::object>(g_error_category_enum).attr(ffplan::to_string(c));
}

/// Name of SystemParams field i (Status::index of a parameter error): m0..m2, I0..I2, l0..l2, r0..r2.
inline std::string param_field_name(int i) {
  static const char* groups = "mIlr";
  return std::string(1, groups[i / 3]) + std::to_string(i % 3);
}

inline bool is_param_error(ErrorCode c) {
  return c == ErrorCode::ParamNotFinite || c == ErrorCode::MassNotPositive || c == ErrorCode::InertiaNotPositive ||
         c == ErrorCode::LengthNegative || c == ErrorCode::ParamOutOfRange || c == ErrorCode::DegenerateCoupling;
}

// Raises `type` (FfplanError or PlanningError) with message `msg` and attributes .code, .category, .field (the
// SystemParams field at fault, e.g. 'l2', or None) and .index (the offending component, or None). With the
// parameters at hand, the message names the offending value.
[[noreturn]] inline void raise_status(PyObject* type, const ffplan::Status& st, std::string msg,
                                      const Params* params = nullptr) {
  py::object field = py::none(), index = py::none();
  if (st.index >= 0) index = py::int_(st.index);
  if (st.index >= 0 && st.index < 12 && is_param_error(st.code)) {
    field = py::str(param_field_name(st.index));
    if (params) {
      const Eigen::Vector3d* g[4] = {&params->m, &params->I, &params->l, &params->r};
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g", (*g[st.index / 3])(st.index % 3));
      msg += " (got " + param_field_name(st.index) + " = " + buf + ")";
    }
  }
  py::object exc = py::reinterpret_borrow<py::object>(type)(msg);
  exc.attr("code") = error_code_member(st.code);
  exc.attr("category") = error_category_member(st.category());
  exc.attr("field") = field;
  exc.attr("index") = index;
  PyErr_SetObject(type, exc.ptr());
  throw py::error_already_set();
}

/// The exception type of a core code: PlanningError for the Infeasible category, FfplanError otherwise.
inline PyObject* error_type(ErrorCode c) {
  return ffplan::category(c) == ffplan::ErrorCategory::Infeasible ? g_planning_error : g_ffplan_error;
}

// Raises `type` with message `msg` for a code (no component information).
[[noreturn]] inline void raise_core(PyObject* type, ErrorCode code, const std::string& msg) {
  raise_status(type, ffplan::Status::error(code, ""), msg);
}

inline void check(const ffplan::Status& st, const Params* params = nullptr) {
  if (!st) raise_status(g_ffplan_error, st, st.message, params);
}

template <class T>
const T& value_or_raise(const ffplan::Result<T>& r) {
  if (!r) raise_status(g_ffplan_error, r.status, r.message());
  return r.value;
}

// ---------------------------------------------------------------------------------------------
// 2. array helpers: numpy in, numpy out; inputs of shape (k,) or (N, k)
// ---------------------------------------------------------------------------------------------
using DArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

inline std::string shape_str(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i) s += ", ";
    s += std::to_string(a.shape(i));
  }
  if (a.ndim() == 1) s += ",";
  return s + ")";
}

// Any real-number array-like as a C-contiguous float64 array; ValueError naming `name` otherwise.
inline DArray as_float_array(py::handle obj, const char* name, const std::string& expected) {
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

inline std::string fmt(double x, const char* f);

/// What a row holds, for the core's range policy (ranges.hpp): angles, rates or accelerations.
enum class Quantity { Angle, Rate, Acceleration };

inline Rows as_rows(py::handle obj, const char* name, int k, Quantity qty = Quantity::Angle) {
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
  // No NaN in, no NaN out: every value must be finite and inside the core's range policy.
  for (py::ssize_t i = 0; i < r.n; ++i) {
    const Eigen::Map<const Eigen::VectorXd> row(r.row(i), k);
    const ffplan::Status st = qty == Quantity::Angle  ? ffplan::check_angles(row)
                              : qty == Quantity::Rate ? ffplan::check_rates(row)
                                                      : ffplan::check_accelerations(row);
    if (!st) {
      const std::string where = r.single ? "" : " (row " + std::to_string(i) + ")";
      const double x = row(st.index);
      const std::string what = std::string(name) + "[" + std::to_string(st.index) + "] = " + fmt(x, "%.17g") + where;
      if (qty == Quantity::Angle && !std::isfinite(x))
        raise_status(g_ffplan_error, st, what + ": " + name + " must be finite");
      raise_status(g_ffplan_error, st, what + ": " + st.message);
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

inline Values as_values(py::handle obj, const char* name) {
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

inline Batch common_batch(std::initializer_list<std::pair<const char*, std::pair<bool, py::ssize_t>>> items) {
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

inline std::pair<bool, py::ssize_t> bs(const Rows& r) { return {r.single, r.n}; }
inline std::pair<bool, py::ssize_t> bs(const Values& v) { return {v.single, v.n}; }

template <int K>
Eigen::Matrix<double, K, 1> vec(const Rows& r, py::ssize_t i) {
  Eigen::Matrix<double, K, 1> x;
  const double* p = r.row(i);
  for (int j = 0; j < K; ++j) x(j) = p[j];
  return x;
}

// Output array of shape inner (single) or (N, *inner).
inline py::array_t<double> make_out(const Batch& b, std::vector<py::ssize_t> inner) {
  if (!b.single) inner.insert(inner.begin(), b.n);
  return py::array_t<double>(inner);
}

inline py::array_t<double> to_numpy(const double* x, py::ssize_t n) {
  py::array_t<double> out(n);
  for (py::ssize_t i = 0; i < n; ++i) out.mutable_data()[i] = x[i];
  return out;
}
template <int K>
py::array_t<double> to_numpy(const Eigen::Matrix<double, K, 1>& x) {
  return to_numpy(x.data(), K);
}

inline V3 vec3_arg(py::handle obj, const char* name) {
  const std::string expected = "(3,)";
  DArray a = as_float_array(obj, name, expected);
  if (a.ndim() != 1 || a.shape(0) != 3)
    throw py::value_error(std::string(name) + " must have shape (3,); got shape " + shape_str(a));
  return V3(a.data()[0], a.data()[1], a.data()[2]);
}

inline double scalar_arg(py::handle obj, const char* name) {
  DArray a = as_float_array(obj, name, "()");
  if (a.ndim() != 0 && !(a.ndim() == 1 && a.shape(0) == 1))
    throw py::value_error(std::string(name) + " must be a real number (a scalar); got shape " + shape_str(a));
  return a.data()[0];
}

inline std::string fmt(double x, const char* f = "%.6g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

// ---------------------------------------------------------------------------------------------
// 3. params (params.hpp)
// ---------------------------------------------------------------------------------------------
inline Params make_params(py::handle m, py::handle I, py::handle l, py::handle r) {
  Params p;
  p.m = vec3_arg(m, "m");
  p.I = vec3_arg(I, "I");
  p.l = vec3_arg(l, "l");
  p.r = vec3_arg(r, "r");
  check(p.validate(), &p);
  return p;
}

inline std::string tuple_str(const V3& v) {
  return "(" + fmt(v(0), "%.10g") + ", " + fmt(v(1), "%.10g") + ", " + fmt(v(2), "%.10g") + ")";
}


// ---------------------------------------------------------------------------------------------
// 4. dynamics (dynamics.hpp)
// ---------------------------------------------------------------------------------------------

// ---------------------------------------------------------------------------------------------
// 5. transform (transform.hpp: CM mount, r0 = 0; general_transform.hpp: r0 > 0, dispatched on r0)
// ---------------------------------------------------------------------------------------------
inline bool cm_mount(const Params& p) { return p.r(0) == 0.0; }

inline ffplan::GeneralCoefficients<double> general_coefficients_or_raise(const Params& p) {
  return value_or_raise(ffplan::general_coefficients(p));
}

// The general-mount transform (general_transform.hpp; r0 > 0): u = sum e_k theta_k, v = |Z|^2, w = arg Z.
inline py::object general_forward_py(const Params& p, const Rows& th, py::object w_ref_obj) {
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
inline py::array_t<double> general_inverse_py(const Params& p, const Values& u, const Values& v, const Values& w,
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
Trajectory sample_plan(const PlanT& pl, ArrayLike t_obj) {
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

constexpr int kMinDegree = 4, kMaxDegree = 3 + ffplan::kMaxShape;  // u(w) of degree 4 (Eq. 28) .. 11

inline int degree_arg(py::handle obj) {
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

inline std::string plan_repr(const PlanD& pl) {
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

inline std::string general_plan_repr(const GeneralPlanPy& g) {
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

// ---------------------------------------------------------------------------------------------
// 7. verify (verify.hpp)
// ---------------------------------------------------------------------------------------------
inline std::string plan_type_message(py::handle obj) {
  return "plan must be a Plan, a GeneralPlan, a RetimedPlan (made by ffplan.plan() or ffplan.retime()) or a Maneuver "
         "(ffplan.plan_maneuver()); got " +
         std::string(py::str(py::type::of(obj).attr("__name__")));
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
inline BoundsD bounds_arg(py::handle obj, const char* name = "b4_bounds") {
  if (obj.is_none()) return BoundsD::unbounded();
  const std::string expected = "(2,) (a pair (lo, hi); None for no bound)";
  DArray a = as_float_array(obj, name, expected);
  if (a.ndim() != 1 || a.shape(0) != 2)
    throw py::value_error(std::string(name) + " must be None or a pair (lo, hi) of real numbers; got shape " + shape_str(a));
  return BoundsD{a.data()[0], a.data()[1]};
}

inline bool is_h_kind(ffplan::Active k) { return k == ffplan::Active::HUpper || k == ffplan::Active::HLower; }

inline std::string active_repr(const ActiveD& a) {
  std::string s = std::string("ActiveConstraint(kind='") + ffplan::to_string(a.kind) + "'";
  if (is_h_kind(a.kind)) s += ", w=" + fmt(a.w, "%.10g");
  return s + ")";
}

inline py::array_t<double> poly_numpy(const ffplan::PlanPoly<double>& p) { return to_numpy(p.c, p.n); }

/// What reachable_attitudes() returns for r0 > 0 (the core's GeneralReachability with lists).
struct GeneralReachPy {
  double lo = 0, hi = 0;
  ffplan::GeneralLimitAt<double> at_lo{}, at_hi{};
  py::list intervals, v_intervals;
  bool truncated = false;
  double scan_lo = 0, scan_hi = 0;
  int n_grid = 0;
};

inline py::object general_reach_py(const Params& p, const V3& th_in, double t1, double t2, const BoundsD& b) {
  ffplan::Result<ffplan::GeneralReachability<double>> r;
  {
    py::gil_scoped_release release;
    r = ffplan::reachable_attitudes_general(p, th_in, t1, t2, b);
  }
  const auto& R = value_or_raise(r);
  if (R.empty()) return py::none();
  GeneralReachPy out;
  const int widest = R.widest();
  for (int i = 0; i < R.n; ++i) out.intervals.append(py::cast(R.ok[i]));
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


// ---------------------------------------------------------------------------------------------
// 9. simulate (simulate.hpp): forward simulation of the feed-forward torques (ffplan::verify)
// ---------------------------------------------------------------------------------------------
/// What simulate() returns: numpy arrays and the error summary.
struct SimulationPy {
  py::object t, theta, theta_full, theta_plan, tau, cm_full;
  double max_tracking_error = 0, final_attitude_error = 0, final_joint_error = 0;
  py::object max_tracking_error_full = py::none(), final_attitude_error_full = py::none(),
             max_model_difference = py::none(), max_cm_drift = py::none();  // None without the full model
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

inline bool same_params(const Params& a, const Params& b) { return a.m == b.m && a.I == b.I && a.l == b.l && a.r == b.r; }

/// A core Simulation as the Python Simulation (numpy arrays; None for the full model's fields when not run).
inline SimulationPy simulation_py(const ffplan::Simulation& sim) {
  SimulationPy out;
  out.t = to_numpy(sim.t.data(), static_cast<py::ssize_t>(sim.t.size()));
  out.theta = rows_numpy<3>(sim.theta);
  out.theta_full = rows_numpy<3>(sim.theta_full);
  out.theta_plan = rows_numpy<3>(sim.theta_plan);
  out.tau = rows_numpy<2>(sim.tau);
  out.cm_full = rows_numpy<2>(sim.cm_full);
  out.max_tracking_error = sim.max_tracking_error;
  out.final_attitude_error = sim.final_attitude_error;
  out.final_joint_error = sim.final_joint_error;
  if (sim.has_full) {
    out.max_tracking_error_full = py::float_(sim.max_tracking_error_full);
    out.final_attitude_error_full = py::float_(sim.final_attitude_error_full);
    out.max_model_difference = py::float_(sim.max_model_difference);
    out.max_cm_drift = py::float_(sim.max_cm_drift);
  }
  out.steps = sim.steps;
  out.steps_full = sim.steps_full;
  return out;
}

/// Options of verify_attitude / simulate as the core takes them (with the Ctrl-C hook).
inline ffplan::VerifyOptions verify_options(double rtol, double atol, int n_check, long max_steps);
inline ffplan::SimOptions sim_options(double rtol, double atol, int n_out, bool full_model, long max_steps,
                                      py::handle theta_start);

/// params given with a plan must be the plan's own (ParamsMismatch otherwise); nullptr: the plan's are used.
inline void check_plan_params(const Params* given, const Params& plans) {
  if (given && !same_params(*given, plans))
    raise_core(g_ffplan_error, ErrorCode::ParamsMismatch,
               "params must be the SystemParams the plan was made for (plan.params), or omitted; to run the plan on "
               "another system use simulate(params, plan, true_params=...)");
}

/// The core's cancel hook for long calls made with the GIL released: takes the GIL every few hundred
/// right-hand sides and asks Python for pending signals (Ctrl-C); the KeyboardInterrupt stays set.
/// It takes the GIL at most every 20 ms, so that other Python threads are not starved meanwhile.
inline ffplan::CancelHook python_cancel_hook() {
  ffplan::CancelHook h;
  h.fn = [](void*) {
    using clock = std::chrono::steady_clock;
    thread_local clock::time_point last{};
    const clock::time_point now = clock::now();
    if (now - last < std::chrono::milliseconds(20)) return false;
    last = now;
    py::gil_scoped_acquire acquire;
    return PyErr_CheckSignals() != 0;
  };
  return h;
}

inline ffplan::VerifyOptions verify_options(double rtol, double atol, int n_check, long max_steps) {
  ffplan::VerifyOptions opt;
  opt.rtol = rtol;
  opt.atol = atol;
  opt.n_check = n_check;
  opt.max_steps = max_steps;
  opt.cancel = python_cancel_hook();
  return opt;
}

inline ffplan::SimOptions sim_options(double rtol, double atol, int n_out, bool full_model, long max_steps,
                                      py::handle theta_start) {
  ffplan::SimOptions opt;
  opt.rtol = rtol;
  opt.atol = atol;
  opt.n_out = n_out;
  opt.full_model = full_model;
  opt.max_steps = max_steps;
  opt.cancel = python_cancel_hook();
  if (!theta_start.is_none()) {
    opt.has_theta_start = true;
    opt.theta_start = vec3_arg(theta_start, "theta_start");
  }
  return opt;
}

/// value_or_raise, except that an interruption re-raises the pending Python exception (KeyboardInterrupt).
template <class T>
const T& value_or_interrupt(const ffplan::Result<T>& r) {
  if (PyErr_Occurred()) throw py::error_already_set();  // a signal handler raised (KeyboardInterrupt) meanwhile
  return value_or_raise(r);
}


}  // namespace ffplan_py
